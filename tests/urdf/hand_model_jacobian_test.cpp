#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

/// Largest |analytic - central difference| over all fingers at `samples` random poses.
double WorstJacobianError(const HandModel& model, int samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double h = 1e-6;
  double worst = 0.0;
  Eigen::Matrix3Xd jacobian;
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd q = model.HomePositions();
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const Joint& joint = model.joints()[model.independent_joints()[i]];
      const double lower = std::isfinite(joint.lower) ? joint.lower : -3.0;
      const double upper = std::isfinite(joint.upper) ? joint.upper : 3.0;
      q[i] = lower + (upper - lower) * unit(rng);
    }
    for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
      const Eigen::Vector3d tip = model.TipJacobian(f, model.FullPositions(q), &jacobian);
      EXPECT_NEAR((tip - model.TipInPalm(f, model.FullPositions(q))).norm(), 0.0, 1e-12);
      const std::vector<int>& vars = model.fingers()[f].variables;
      EXPECT_EQ(jacobian.cols(), static_cast<Eigen::Index>(vars.size()));
      for (std::size_t c = 0; c < vars.size(); ++c) {
        Eigen::VectorXd plus = q, minus = q;
        plus[vars[c]] += h;
        minus[vars[c]] -= h;
        const Eigen::Vector3d numeric = (model.TipInPalm(f, model.FullPositions(plus)) -
                                         model.TipInPalm(f, model.FullPositions(minus))) /
                                        (2 * h);
        worst = std::max(worst, (numeric - jacobian.col(static_cast<Eigen::Index>(c))).norm());
      }
    }
  }
  return worst;
}

TEST(HandModelJacobian, MatchesFiniteDifferencesOnBh4WithMimicDistal) {
  const HandModel model = HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                              HandModel::DefaultFingers());
  EXPECT_LT(WorstJacobianError(model, 50, 7), 1e-8);
}

TEST(HandModelJacobian, MatchesFiniteDifferencesOnAllegro) {
  const HandModel model = HandModel::FromFile(
      std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf", {{"thumb", "link_15.0_tip"},
                                                                       {"index", "link_3.0_tip"},
                                                                       {"middle", "link_7.0_tip"},
                                                                       {"ring", "link_11.0_tip"}});
  EXPECT_LT(WorstJacobianError(model, 50, 11), 1e-8);
}

// The Allegro's distal links with the fingertip as a tip offset (a URDF without tip links):
// the tips equal those of its fixed tip links (link_N_tip, 38.7 and 54.3 mm along z), and the
// Jacobian still matches finite differences.
TEST(HandModelJacobian, ATipOffsetOnTheDistalLinkIsItsFixedTipLink) {
  const std::string path = std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf";
  const HandModel tips = HandModel::FromFile(path, {{"thumb", "link_15.0_tip"},
                                                    {"index", "link_3.0_tip"},
                                                    {"middle", "link_7.0_tip"},
                                                    {"ring", "link_11.0_tip"}});
  const Eigen::Vector3d finger(0, 0, 0.0387), thumb(0, 0, 0.0543);
  const HandModel offsets = HandModel::FromFile(path, {{"thumb", "link_15.0", thumb},
                                                       {"index", "link_3.0", finger},
                                                       {"middle", "link_7.0", finger},
                                                       {"ring", "link_11.0", finger}});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int s = 0; s < 20; ++s) {
    Eigen::VectorXd q = tips.HomePositions();
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const IndependentBounds& b = tips.independent_bounds()[static_cast<size_t>(i)];
      q[i] = b.lower + (b.upper - b.lower) * unit(rng);
    }
    for (int f = 0; f < 4; ++f) {
      EXPECT_LT((offsets.TipInPalm(f, offsets.FullPositions(q)) -
                 tips.TipInPalm(f, tips.FullPositions(q)))
                    .norm(),
                1e-12);
    }
  }
  EXPECT_NEAR(offsets.FingerLength(1), tips.FingerLength(1), 1e-12);
  EXPECT_LT(WorstJacobianError(offsets, 30, 13), 1e-8);
}

TEST(HandModelJacobian, MatchesFiniteDifferencesWithChainedMimicsAndPrismatic) {
  // j_b follows j_a with multiplier -1.5 through j_c (multiplier 3 then -0.5); a prismatic
  // slide and a thumb-like joint that mimics a joint outside its own chain.
  const char* xml = R"(<robot name="mixed">
    <link name="base"/><link name="la"/><link name="lb"/><link name="lc"/><link name="tip"/>
    <link name="side"/><link name="side_tip"/>
    <joint name="j_a" type="revolute"><parent link="base"/><child link="la"/>
      <origin rpy="0.3 -0.2 0.1"/><axis xyz="0 1 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j_c" type="continuous"><parent link="base"/><child link="side"/>
      <origin xyz="0 0.1 0"/><axis xyz="1 0 0"/><mimic joint="j_a" multiplier="3"/></joint>
    <joint name="j_side_tip" type="fixed"><parent link="side"/><child link="side_tip"/>
      <origin xyz="0.05 0.02 0.03"/></joint>
    <joint name="j_b" type="revolute"><parent link="la"/><child link="lb"/>
      <origin xyz="0.1 0 0" rpy="0 0.5 0"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" velocity="1" effort="1"/>
      <mimic joint="j_c" multiplier="-0.5" offset="0.2"/></joint>
    <joint name="j_s" type="prismatic"><parent link="lb"/><child link="lc"/>
      <origin xyz="0.08 0.01 0"/><axis xyz="1 1 0"/>
      <limit lower="0" upper="0.04" velocity="1" effort="1"/></joint>
    <joint name="j_t" type="revolute"><parent link="lc"/><child link="tip"/>
      <origin xyz="0.05 0 0.01"/><axis xyz="0 1 0"/>
      <limit lower="-1" upper="1.5" velocity="1" effort="1"/></joint>
  </robot>)";
  const HandModel model = HandModel::FromString(xml, {{"main", "tip"}, {"side", "side_tip"}});
  EXPECT_EQ(model.fingers()[0].variables.size(), 3u);              // j_a, j_s, j_t
  EXPECT_EQ(model.fingers()[1].variables, (std::vector<int>{0}));  // j_c follows j_a
  EXPECT_LT(WorstJacobianError(model, 50, 3), 1e-8);
}

TEST(HandModelJacobian, FullPositionsIntoMatchesFullPositions) {
  const HandModel model = HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                              HandModel::DefaultFingers());
  Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(12, -0.2, 1.2);
  Eigen::VectorXd full = Eigen::VectorXd::Constant(3, 9.0);  // wrong size: resized
  model.FullPositionsInto(q, &full);
  EXPECT_EQ(full, model.FullPositions(q));
  q[2] = 0.5;
  model.FullPositionsInto(q, &full);  // reused: stale values overwritten
  EXPECT_EQ(full, model.FullPositions(q));
}

TEST(HandModelFk, TipInPalmAgreesWithLinkPosesOnRandomBh4Poses) {
  const HandModel model = HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                              HandModel::DefaultFingers());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-0.35, 1.6);
  for (int s = 0; s < 20; ++s) {
    Eigen::VectorXd q(12);
    for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = angle(rng);
    const Eigen::VectorXd full = model.FullPositions(model.Clamp(q));
    const auto poses = model.LinkPosesInRoot(full);
    ASSERT_EQ(poses.size(), model.links().size());
    for (int f = 0; f < 4; ++f) {
      const Eigen::Vector3d tip = model.TipInPalm(f, full);
      EXPECT_NEAR((poses[model.fingers()[f].tip_link].translation() - tip).norm(), 0.0, 1e-12);
      // Rigid links: the fingertip stays at the summed link length from the proximal joint.
      const int proximal = model.LinkIndex(model.fingers()[f].name + "_proximal");
      const double reach = (tip - poses[proximal].translation()).norm();
      EXPECT_LE(reach, model.FingerLength(f) + 1e-12);
      EXPECT_GT(reach, 0.3 * model.FingerLength(f));
    }
  }
}

}  // namespace
}  // namespace teleop::urdf
