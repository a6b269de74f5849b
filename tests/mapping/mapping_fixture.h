#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// BH4 model, a still human hand in its palm frame, and helpers to drive a TeleopMapper.
class MapperFixture : public ::testing::Test {
 protected:
  static constexpr int64_t kPeriodNs = 33333333;  // 30 Hz

  void SetUp() override {
    model_ = urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                       urdf::HandModel::DefaultFingers());
    rest_ = {{0.055, 0.080, -0.012}, {0.110, 0.028, 0.0}, {0.118, 0.0, 0.002}, {0.108, -0.028, 0.0}};
  }

  MapperOptions Options() const {
    MapperOptions o;
    o.filter.enabled = false;  // exact arithmetic in tests unless a test turns it on
    return o;
  }

  HandObservation Observe(const std::vector<Eigen::Vector3d>& tips, std::vector<bool> seen = {}) {
    HandObservation obs;
    obs.stamp_ns = frame_ * kPeriodNs;
    ++frame_;
    for (size_t i = 0; i < tips.size(); ++i) obs.tips.push_back({seen.empty() || seen[i], tips[i]});
    return obs;
  }

  /// Runs initialization on the rest pose; returns the last output.
  MapperOutput Initialize(TeleopMapper& mapper) {
    mapper.StartInitialization();
    MapperOutput out;
    for (int i = 0; i < mapper.options().init.frames; ++i) out = mapper.Update(Observe(rest_));
    return out;
  }

  /// Largest |step| / (velocity limit * dt) over joints between two outputs (<= 1 is safe).
  double StepRatio(const MapperOutput& a, const MapperOutput& b) const {
    double worst = 0;
    const double dt = std::min((b.stamp_ns - a.stamp_ns) * 1e-9, 0.1);
    const auto& ind = model_.independent_joints();
    for (size_t i = 0; i < ind.size(); ++i) {
      const double v = model_.joints()[ind[i]].velocity_limit;
      const double step = std::abs(b.positions[static_cast<Eigen::Index>(i)] - a.positions[static_cast<Eigen::Index>(i)]);
      if (step > 0) worst = std::max(worst, dt > 0 ? step / (v * dt) : 1e9);
    }
    return worst;
  }

  /// True if every independent position is within its URDF limits.
  bool WithinLimits(const MapperOutput& out) const {
    const auto& ind = model_.independent_joints();
    for (size_t i = 0; i < ind.size(); ++i) {
      const auto& j = model_.joints()[ind[i]];
      const double q = out.positions[static_cast<Eigen::Index>(i)];
      if (!(q >= j.lower - 1e-12 && q <= j.upper + 1e-12)) return false;
    }
    return true;
  }

  std::vector<Eigen::Vector3d> Moved(int finger, const Eigen::Vector3d& delta) const {
    auto tips = rest_;
    tips[static_cast<size_t>(finger)] += delta;
    return tips;
  }

  urdf::HandModel model_;
  std::vector<Eigen::Vector3d> rest_;
  int64_t frame_ = 0;
};

}  // namespace teleop::mapping
