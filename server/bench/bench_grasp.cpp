#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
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

/// This thread's CPU time (µs): unlike the wall clock, it leaves out the time the thread
/// waited for a core (on a loaded machine most of a wall-clock p99).
double ThreadCpuUs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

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
  const auto collision = grasp::HandCollision::FromFile(urdf_path, model);
  app::GraspMonitor monitor(collision, model);
  // The same frames with the quality on its worker thread (as `serve` runs it): the frame
  // loop's cost, and the quality's latency from handover to result. Each frame waits for
  // its result before the next (a paced source whose frames come slower than the quality).
  app::GraspMonitor async(collision, model);
  async.SetAsynchronous(true);
  std::cerr << "bench grasp: " << kFrames << " frames of contacts + quality, BH4 and one ball\n";
  std::vector<double> us, cpu_us, loop_us, loop_cpu_us, latency_us, compute_us;
  us.reserve(kFrames);
  double contacts = 0.0;
  int closure = 0, async_closure = 0;
  for (int frame = 0; frame < kFrames; ++frame) {
    Eigen::VectorXd q = model.HomePositions();
    const double curl = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * frame / 400.0);
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
      q[i] = joint.lower + curl * 0.8 * (joint.upper - joint.lower);
    }
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = ThreadCpuUs();
    const app::GraspState state = monitor.Evaluate(scene.geometry(), model.Clamp(q));
    cpu_us.push_back(ThreadCpuUs() - cpu_start);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
                     .count());
    contacts += static_cast<double>(state.contacts.size());
    closure += state.quality[0].force_closure;
    const auto loop_start = std::chrono::steady_clock::now();
    const double loop_cpu_start = ThreadCpuUs();
    async.Evaluate(scene.geometry(), model.Clamp(q));
    loop_cpu_us.push_back(ThreadCpuUs() - loop_cpu_start);
    loop_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - loop_start)
            .count());
    if (async.worker()->WaitFor(frame + 1, std::chrono::seconds(1))) {
      const auto result = async.worker()->Latest();
      latency_us.push_back(result->latency_us);
      compute_us.push_back(result->compute_us);
      async_closure += result->quality[0].force_closure;
    }
  }
  return {{"grasp_contacts_quality_us_median", Percentile(us, 0.5)},
          {"grasp_contacts_quality_us_p99", Percentile(us, 0.99)},
          {"grasp_contacts_per_frame_mean", contacts / kFrames},
          {"grasp_force_closure_frames", closure},
          {"grasp_contacts_quality_cpu_us_p99", Percentile(cpu_us, 0.99)},
          {"grasp_frame_loop_us_median", Percentile(loop_us, 0.5)},
          {"grasp_frame_loop_cpu_us_median", Percentile(loop_cpu_us, 0.5)},
          {"grasp_frame_loop_cpu_us_p99", Percentile(loop_cpu_us, 0.99)},
          {"grasp_frame_loop_us_p99", Percentile(loop_us, 0.99)},
          {"grasp_quality_latency_us_median", Percentile(latency_us, 0.5)},
          {"grasp_quality_latency_us_p99", Percentile(latency_us, 0.99)},
          {"grasp_quality_compute_us_p99", Percentile(compute_us, 0.99)},
          {"grasp_async_results", latency_us.size()},
          {"grasp_async_force_closure_frames", async_closure}};
}

}  // namespace teleop::server::bench
