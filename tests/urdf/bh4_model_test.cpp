#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

const std::string kBh4 = std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf";

HandModel Bh4() { return HandModel::FromFile(kBh4, HandModel::DefaultFingers()); }

/// Finger dimensions stated at the top of urdf/bh4.urdf.
struct Bh4Finger {
  const char* name;
  Eigen::Vector3d base;
  double yaw;  ///< the base rpy yaw (thumb only non-zero, with roll -1.2)
  double lengths[3];
};

const Bh4Finger kFingers[] = {
    {"thumb", {0.0, 0.04, -0.02}, 0.6, {0.045, 0.035, 0.030}},
    {"index", {0.05, 0.03, 0.0}, 0.0, {0.050, 0.035, 0.028}},
    {"middle", {0.05, 0.0, 0.0}, 0.0, {0.055, 0.038, 0.028}},
    {"ring", {0.05, -0.03, 0.0}, 0.0, {0.050, 0.035, 0.026}},
};

TEST(HandModelBh4, DefaultFingerTable) {
  const std::vector<FingerSpec> fingers = HandModel::DefaultFingers();
  ASSERT_EQ(fingers.size(), 4u);
  const char* names[] = {"thumb", "index", "middle", "ring"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(fingers[i].name, names[i]);
    EXPECT_EQ(fingers[i].tip_link, std::string(names[i]) + "_tip");
  }
}

TEST(HandModelBh4, LoadsFourFingersWithThreeIndependentJointsEach) {
  const HandModel model = Bh4();
  EXPECT_EQ(model.name(), "bh4");
  EXPECT_EQ(model.links()[model.root_link()].name, "palm");
  ASSERT_EQ(model.fingers().size(), 4u);
  EXPECT_EQ(model.independent_joints().size(), 12u);
  EXPECT_EQ(model.joints().size(), 20u);
  for (const Bh4Finger& spec : kFingers) {
    const int f = model.FingerIndex(spec.name);
    ASSERT_GE(f, 0) << spec.name;
    EXPECT_EQ(model.fingers()[f].variables.size(), 3u) << spec.name;
    const std::string n = spec.name;
    for (const char* suffix : {"_abduction", "_proximal", "_middle"}) {
      const int j = model.JointIndex(n + suffix);
      ASSERT_GE(j, 0) << n + suffix;
      EXPECT_GE(model.joints()[j].independent_index, 0) << n + suffix;
      EXPECT_GT(model.joints()[j].velocity_limit, 0.0);
      EXPECT_GT(model.joints()[j].effort_limit, 0.0);
    }
    const Joint& distal = model.joints()[model.JointIndex(n + "_distal")];
    ASSERT_TRUE(distal.mimic.has_value());
    EXPECT_EQ(distal.mimic->source, model.JointIndex(n + "_middle"));
    EXPECT_EQ(distal.independent_index, -1);
  }
}

TEST(HandModelBh4, HomeTipsMatchStatedDimensions) {
  const HandModel model = Bh4();
  const Eigen::VectorXd home = model.HomePositions();
  EXPECT_TRUE(home.isZero());  // every BH4 joint range contains 0
  const Eigen::VectorXd full = model.FullPositions(home);
  for (const Bh4Finger& spec : kFingers) {
    const double length = spec.lengths[0] + spec.lengths[1] + spec.lengths[2];
    // At home a finger is straight along its base x axis; the base yaw turns it in the palm
    // plane (the thumb's roll about that axis does not move a straight finger).
    const Eigen::Vector3d expected =
        spec.base + length * Eigen::Vector3d(std::cos(spec.yaw), std::sin(spec.yaw), 0.0);
    const int f = model.FingerIndex(spec.name);
    EXPECT_NEAR((model.TipInPalm(f, full) - expected).norm(), 0.0, 1e-9) << spec.name;
    EXPECT_NEAR(model.FingerLength(f), length, 1e-9) << spec.name;
  }
}

TEST(HandModelBh4, DistalFollowsMiddleAndFlexionCurlsTowardPalmSide) {
  const HandModel model = Bh4();
  Eigen::VectorXd q = model.HomePositions();
  const int index = model.FingerIndex("index");
  const int proximal = model.joints()[model.JointIndex("index_proximal")].independent_index;
  const int middle = model.joints()[model.JointIndex("index_middle")].independent_index;
  q[proximal] = 0.4;
  q[middle] = 1.0;
  const Eigen::VectorXd full = model.FullPositions(q);
  EXPECT_DOUBLE_EQ(full[model.JointIndex("index_distal")], 0.8 * 1.0);
  // Planar chain in the x-z plane of the palm, by hand: angles 0.4, 1.4, 2.2 below +x.
  const double x = 0.05 + 0.050 * std::cos(0.4) + 0.035 * std::cos(1.4) + 0.028 * std::cos(2.2);
  const double z = -(0.050 * std::sin(0.4) + 0.035 * std::sin(1.4) + 0.028 * std::sin(2.2));
  const Eigen::Vector3d tip = model.TipInPalm(index, full);
  EXPECT_NEAR((tip - Eigen::Vector3d(x, 0.03, z)).norm(), 0.0, 1e-9);
  EXPECT_LT(tip.z(), -0.05);  // below the palm surface: a button press is reachable
}

TEST(HandModelBh4, PinchBetweenThumbAndIndexIsReachableWithinLimits) {
  const HandModel model = Bh4();
  const int thumb = model.FingerIndex("thumb");
  const int index = model.FingerIndex("index");
  const Finger& thumb_finger = model.fingers()[thumb];
  const Finger& index_finger = model.fingers()[index];
  // Coarse grid over both fingers, then coordinate descent refinement of the best pair.
  auto distance = [&](const Eigen::VectorXd& q) {
    const Eigen::VectorXd full = model.FullPositions(q);
    return (model.TipInPalm(thumb, full) - model.TipInPalm(index, full)).norm();
  };
  std::vector<int> vars = thumb_finger.variables;
  vars.insert(vars.end(), index_finger.variables.begin(), index_finger.variables.end());
  Eigen::VectorXd best = model.HomePositions();
  double best_d = distance(best);
  const int steps = 5;
  Eigen::VectorXd q = best;
  for (int code = 0; code < static_cast<int>(std::pow(steps, vars.size())); ++code) {
    int c = code;
    for (int v : vars) {
      const Joint& joint = model.joints()[model.independent_joints()[v]];
      q[v] = joint.lower + (joint.upper - joint.lower) * (c % steps) / (steps - 1);
      c /= steps;
    }
    const double d = distance(q);
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  for (double step = 0.1; step > 1e-4; step *= 0.5) {
    for (bool improved = true; improved;) {
      improved = false;
      for (int v : vars) {
        for (double sign : {-1.0, 1.0}) {
          Eigen::VectorXd trial = best;
          trial[v] += sign * step;
          trial = model.Clamp(trial);
          const double d = distance(trial);
          if (d < best_d - 1e-12) {
            best_d = d;
            best = trial;
            improved = true;
          }
        }
      }
    }
  }
  RecordProperty("pinch_distance_m", std::to_string(best_d));
  EXPECT_LT(best_d, 0.005);
  EXPECT_EQ(model.Clamp(best), best);
  // The pinch happens below the palm, in front of it.
  const Eigen::Vector3d tip = model.TipInPalm(index, model.FullPositions(best));
  EXPECT_LT(tip.z(), -0.015);
  EXPECT_GT(tip.x(), 0.05);
}

TEST(HandModelBh4, PassesCheckUrdf) {
  if (!std::filesystem::exists("/usr/bin/check_urdf")) GTEST_SKIP() << "check_urdf missing";
  const std::string command = "/usr/bin/check_urdf '" + kBh4 + "' > /dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0);
}

}  // namespace
}  // namespace teleop::urdf
