#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include "common/data_paths.h"
#include "grasp/hand_collision.h"
#include "mapping/scene.h"
#include "server/app/grasp_monitor.h"
#include "server/bench/bench.h"
#include "urdf/hand_model.h"

namespace teleop::server::bench {
namespace {

constexpr int kFrames = 2000;

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const auto index = static_cast<size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(index), values.end());
  return values[index];
}

}  // namespace

nlohmann::json BenchGrasp() {
  const std::string urdf_path = common::DefaultUrdfPath().string();
  const urdf::HandModel model =
      urdf::HandModel::FromFile(urdf_path, urdf::HandModel::DefaultFingers());
  // One 3 cm ball under the thumb, index and middle; the fingers curl in and out of it.
  mapping::SceneOptions options;
  mapping::ObjectOptions ball;
  ball.object.radius_m = 0.03;
  ball.offset_m = {-0.02, 0.0, -0.045};
  options.objects = {ball};
  const mapping::Scene scene(model, options);
  app::GraspMonitor monitor(grasp::HandCollision::FromFile(urdf_path, model), model);
  std::cerr << "bench grasp: " << kFrames << " frames of contacts + quality, BH4 and one ball\n";
  std::vector<double> us;
  us.reserve(kFrames);
  double contacts = 0.0;
  int closure = 0;
  for (int frame = 0; frame < kFrames; ++frame) {
    Eigen::VectorXd q = model.HomePositions();
    const double curl = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * frame / 400.0);
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
      q[i] = joint.lower + curl * 0.8 * (joint.upper - joint.lower);
    }
    const auto start = std::chrono::steady_clock::now();
    const app::GraspState state = monitor.Evaluate(scene.geometry(), model.Clamp(q));
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
                     .count());
    contacts += static_cast<double>(state.contacts.size());
    closure += state.quality[0].force_closure;
  }
  return {{"grasp_contacts_quality_us_median", Percentile(us, 0.5)},
          {"grasp_contacts_quality_us_p99", Percentile(us, 0.99)},
          {"grasp_contacts_per_frame_mean", contacts / kFrames},
          {"grasp_force_closure_frames", closure}};
}

}  // namespace teleop::server::bench
