#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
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

}  // namespace

nlohmann::json BenchIk() {
  const urdf::HandModel model =
      urdf::HandModel::FromFile(common::DefaultUrdfPath(), urdf::HandModel::DefaultFingers());
  mapping::HandIk ik(model);
  const std::vector<std::vector<Eigen::Vector3d>> frames = Trajectory(model);
  std::vector<mapping::FingerIkResult> results;

  double step_sum_m = 0.0;
  for (int frame = 1; frame < kTrajectoryFrames; ++frame) {
    for (size_t f = 0; f < frames[0].size(); ++f) {
      step_sum_m += (frames[frame][f] - frames[frame - 1][f]).norm();
    }
  }
  const double step_mean_mm =
      1e3 * step_sum_m / (static_cast<double>(kTrajectoryFrames - 1) * frames[0].size());

  std::cerr << "bench ik: " << kWarmSolves << " warm whole-hand solves (" << model.name() << ", "
            << model.fingers().size() << " fingers, mean tip step " << step_mean_mm << " mm)\n";
  std::vector<double> warm_us;
  warm_us.reserve(kWarmSolves);
  Eigen::VectorXd q = SmoothPose(model, 0);
  ik.SolveHand(frames[0], q, results);
  int warm_not_converged = 0;
  for (int solve = 0; solve < kWarmSolves; ++solve) {
    const auto& targets = frames[static_cast<size_t>((solve + 1) % kTrajectoryFrames)];
    const auto start = std::chrono::steady_clock::now();
    ik.SolveHand(targets, q, results);
    warm_us.push_back(Microseconds(start, std::chrono::steady_clock::now()));
    for (const auto& result : results) {
      warm_not_converged += result.status != mapping::IkStatus::kConverged;
    }
  }

  std::cerr << "bench ik: " << kColdSolves << " cold whole-hand solves from home\n";
  std::vector<double> cold_us;
  cold_us.reserve(kColdSolves);
  int cold_not_converged = 0;
  for (int solve = 0; solve < kColdSolves; ++solve) {
    const auto& targets = frames[static_cast<size_t>(solve * 7 % kTrajectoryFrames)];
    Eigen::VectorXd cold = model.HomePositions();
    const auto start = std::chrono::steady_clock::now();
    ik.SolveHand(targets, cold, results);
    cold_us.push_back(Microseconds(start, std::chrono::steady_clock::now()));
    for (const auto& result : results) {
      cold_not_converged += result.status != mapping::IkStatus::kConverged;
    }
  }

  std::cerr << "bench ik: " << kOutOfReachSolves << " warm single-finger solves 5 cm out of reach\n";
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

  return {{"ik_hand_warm_us_median", Percentile(warm_us, 0.5)},
          {"ik_hand_warm_us_p99", Percentile(warm_us, 0.99)},
          {"ik_hand_cold_us_median", Percentile(cold_us, 0.5)},
          {"ik_hand_cold_us_p99", Percentile(cold_us, 0.99)},
          {"ik_hand_warm_tip_step_mm_mean", step_mean_mm},
          {"ik_hand_warm_fingers_not_converged", warm_not_converged},
          {"ik_hand_cold_fingers_not_converged", cold_not_converged},
          {"ik_finger_out_of_reach_us_median", Percentile(out_us, 0.5)}};
}

}  // namespace teleop::server::bench
