#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/data_paths.h"
#include "mapping/ik.h"
#include "server/bench/bench.h"
#include "urdf/hand_model.h"

namespace teleop::server::bench {

namespace {

constexpr int kTrajectoryFrames = 800;  // one period of the smooth motion
constexpr int kWarmSolves = 20000;
constexpr int kColdSolves = 2000;
constexpr int kOutOfReachSolves = 2000;
constexpr int kSharedWarmSolves = 5000;
constexpr int kSharedColdSolves = 500;

/// Independent positions of a smooth periodic motion through most of each joint's range.
Eigen::VectorXd SmoothPose(const urdf::HandModel& model, int frame) {
  Eigen::VectorXd q = model.HomePositions();
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
    const double lower = std::isfinite(joint.lower) ? joint.lower : -1.0;
    const double upper = std::isfinite(joint.upper) ? joint.upper : 1.0;
    const double cycles = 1.0 + static_cast<double>(i % 3);
    const double phase = 2.0 * std::numbers::pi * (cycles * frame / kTrajectoryFrames) + 0.7 * i;
    q[i] = 0.5 * (lower + upper) + 0.4 * (upper - lower) * std::sin(phase);
  }
  return q;
}

std::vector<std::vector<Eigen::Vector3d>> Trajectory(const urdf::HandModel& model) {
  std::vector<std::vector<Eigen::Vector3d>> frames;
  for (int frame = 0; frame < kTrajectoryFrames; ++frame) {
    const Eigen::VectorXd full = model.FullPositions(SmoothPose(model, frame));
    std::vector<Eigen::Vector3d>& tips = frames.emplace_back();
    for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
      tips.push_back(model.TipInPalm(f, full));
    }
  }
  return frames;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const auto index = static_cast<size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(index), values.end());
  return values[index];
}

double Microseconds(std::chrono::steady_clock::time_point from,
                    std::chrono::steady_clock::time_point to) {
  return std::chrono::duration<double, std::micro>(to - from).count();
}

/// Warm (along the trajectory) and cold (from home) whole-hand solve times of one hand.
struct HandTimes {
  std::vector<double> warm_us, cold_us;
  int warm_not_converged = 0, cold_not_converged = 0;
};

HandTimes TimeHand(const urdf::HandModel& model, int warm_solves, int cold_solves) {
  mapping::HandIk ik(model);
  const std::vector<std::vector<Eigen::Vector3d>> frames = Trajectory(model);
  std::vector<mapping::FingerIkResult> results;
  HandTimes times;
  times.warm_us.reserve(static_cast<size_t>(warm_solves));
  Eigen::VectorXd q = SmoothPose(model, 0);
  ik.SolveHand(frames[0], q, results);
  for (int solve = 0; solve < warm_solves; ++solve) {
    const auto& targets = frames[static_cast<size_t>((solve + 1) % kTrajectoryFrames)];
    const auto start = std::chrono::steady_clock::now();
    ik.SolveHand(targets, q, results);
    times.warm_us.push_back(Microseconds(start, std::chrono::steady_clock::now()));
    for (const auto& result : results)
      times.warm_not_converged += result.status != mapping::IkStatus::kConverged;
  }
  times.cold_us.reserve(static_cast<size_t>(cold_solves));
  for (int solve = 0; solve < cold_solves; ++solve) {
    const auto& targets = frames[static_cast<size_t>(solve * 7 % kTrajectoryFrames)];
    Eigen::VectorXd cold = model.HomePositions();
    const auto start = std::chrono::steady_clock::now();
    ik.SolveHand(targets, cold, results);
    times.cold_us.push_back(Microseconds(start, std::chrono::steady_clock::now()));
    for (const auto& result : results)
      times.cold_not_converged += result.status != mapping::IkStatus::kConverged;
  }
  return times;
}

/// The default hand mounted on a two-joint wrist (flexion, deviation) under a forearm root:
/// the wrist lies on every finger's chain, so the IK solves all fingers as one group.
urdf::HandModel OnWrist(const urdf::HandModel& hand) {
  std::ifstream in(common::DefaultUrdfPath());
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string root = hand.links()[hand.root_link()].name;
  const std::string wrist =
      "<link name=\"bench_forearm\"/><link name=\"bench_wrist\"/>"
      "<joint name=\"bench_wrist_flex\" type=\"revolute\"><parent link=\"bench_forearm\"/>"
      "<child link=\"bench_wrist\"/><origin xyz=\"-0.05 0 0\"/><axis xyz=\"0 1 0\"/>"
      "<limit lower=\"-0.6\" upper=\"0.6\" velocity=\"2\" effort=\"1\"/></joint>"
      "<joint name=\"bench_wrist_dev\" type=\"revolute\"><parent link=\"bench_wrist\"/>"
      "<child link=\"" +
      root +
      "\"/><origin xyz=\"0.05 0 0\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-0.4\" upper=\"0.4\" velocity=\"2\" effort=\"1\"/></joint>";
  const size_t end = xml.rfind("</robot>");
  if (end == std::string::npos)
    throw std::runtime_error("bench ik: no </robot> in the default URDF");
  xml.insert(end, wrist);
  return urdf::HandModel::FromString(xml, urdf::HandModel::DefaultFingers());
}

}  // namespace

nlohmann::json BenchIk() {
  const urdf::HandModel model =
      urdf::HandModel::FromFile(common::DefaultUrdfPath(), urdf::HandModel::DefaultFingers());
  mapping::HandIk ik(model);
  const std::vector<std::vector<Eigen::Vector3d>> frames = Trajectory(model);

  double step_sum_m = 0.0;
  for (int frame = 1; frame < kTrajectoryFrames; ++frame) {
    for (size_t f = 0; f < frames[0].size(); ++f) {
      step_sum_m += (frames[frame][f] - frames[frame - 1][f]).norm();
    }
  }
  const double step_mean_mm =
      1e3 * step_sum_m / (static_cast<double>(kTrajectoryFrames - 1) * frames[0].size());

  std::cerr << "bench ik: " << kWarmSolves << " warm and " << kColdSolves
            << " cold (from home) whole-hand solves (" << model.name() << ", "
            << model.fingers().size() << " fingers, mean tip step " << step_mean_mm << " mm)\n";
  const HandTimes hand = TimeHand(model, kWarmSolves, kColdSolves);
  const urdf::HandModel wrist_hand = OnWrist(model);
  std::cerr << "bench ik: " << kSharedWarmSolves << " warm and " << kSharedColdSolves
            << " cold whole-hand solves on a 2-joint wrist shared by every finger\n";
  const HandTimes shared = TimeHand(wrist_hand, kSharedWarmSolves, kSharedColdSolves);

  std::cerr << "bench ik: " << kOutOfReachSolves
            << " warm single-finger solves 5 cm out of reach\n";
  std::vector<double> out_us;
  out_us.reserve(kOutOfReachSolves);
  Eigen::VectorXd held = model.HomePositions();
  const Eigen::Vector3d home_tip = model.TipInPalm(0, model.FullPositions(held));
  const Eigen::Vector3d away = home_tip + 0.05 * home_tip.normalized();
  for (int solve = 0; solve < kOutOfReachSolves; ++solve) {
    const double wobble = 0.002 * std::sin(0.01 * solve);
    const Eigen::Vector3d target = away + Eigen::Vector3d(0.0, wobble, 0.0);
    const auto start = std::chrono::steady_clock::now();
    ik.SolveFinger(0, target, held);
    out_us.push_back(Microseconds(start, std::chrono::steady_clock::now()));
  }

  return {{"ik_hand_warm_us_median", Percentile(hand.warm_us, 0.5)},
          {"ik_hand_warm_us_p99", Percentile(hand.warm_us, 0.99)},
          {"ik_hand_cold_us_median", Percentile(hand.cold_us, 0.5)},
          {"ik_hand_cold_us_p99", Percentile(hand.cold_us, 0.99)},
          {"ik_hand_warm_tip_step_mm_mean", step_mean_mm},
          {"ik_hand_warm_fingers_not_converged", hand.warm_not_converged},
          {"ik_hand_cold_fingers_not_converged", hand.cold_not_converged},
          {"ik_hand_shared_joints_warm_us_median", Percentile(shared.warm_us, 0.5)},
          {"ik_hand_shared_joints_warm_us_p99", Percentile(shared.warm_us, 0.99)},
          {"ik_hand_shared_joints_cold_us_median", Percentile(shared.cold_us, 0.5)},
          {"ik_hand_shared_joints_warm_fingers_not_converged", shared.warm_not_converged},
          {"ik_finger_out_of_reach_us_median", Percentile(out_us, 0.5)}};
}

}  // namespace teleop::server::bench
