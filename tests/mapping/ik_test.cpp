#include "mapping/ik.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "urdf/hand_model.h"

namespace teleop::mapping {
namespace {

constexpr double kRoundTripTolerance = 1e-4;  // 0.1 mm
constexpr double kNearestSlack = 5e-4;        // 0.5 mm above the best sampled point

std::string DataPath(const std::string& name) {
  return std::string(TELEOP_TEST_DATA_DIR) + "/" + name;
}

urdf::HandModel Bh4() {
  return urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                   urdf::HandModel::DefaultFingers());
}

std::vector<urdf::FingerSpec> AllegroFingers() {
  return {{"thumb", "link_15.0_tip"},
          {"index", "link_3.0_tip"},
          {"middle", "link_7.0_tip"},
          {"ring", "link_11.0_tip"}};
}

/// Every hand the suite runs on: BH4, the redundant 3-finger test hand, Allegro if copied.
std::vector<urdf::HandModel> Hands() {
  std::vector<urdf::HandModel> hands{Bh4()};
  hands.push_back(urdf::HandModel::FromFile(
      DataPath("redundant_hand.urdf"),
      {{"thumb", "thumb_tip"}, {"index", "index_tip"}, {"middle", "middle_tip"}}));
  if (std::filesystem::exists(DataPath("allegro_hand_right.urdf"))) {
    hands.push_back(
        urdf::HandModel::FromFile(DataPath("allegro_hand_right.urdf"), AllegroFingers()));
    // Its distal links with the fingertips as tip offsets (a URDF without tip links).
    const Eigen::Vector3d finger(0, 0, 0.0387), thumb(0, 0, 0.0543);
    hands.push_back(urdf::HandModel::FromFile(DataPath("allegro_hand_right.urdf"),
                                              {{"thumb", "link_15.0", thumb},
                                               {"index", "link_3.0", finger},
                                               {"middle", "link_7.0", finger},
                                               {"ring", "link_11.0", finger}}));
  }
  return hands;
}

/// Uniform independent positions within limits (continuous joints: [-pi, pi]).
Eigen::VectorXd RandomWithinLimits(const urdf::HandModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.independent_joints().size()));
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
    const double lower = std::isfinite(joint.lower) ? joint.lower : -M_PI;
    const double upper = std::isfinite(joint.upper) ? joint.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lower, upper)(rng);
  }
  return q;
}

void ExpectWithinLimits(const urdf::HandModel& model, const Eigen::VectorXd& q) {
  ASSERT_TRUE(q.allFinite());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
    EXPECT_GE(q[i], joint.lower) << joint.name;
    EXPECT_LE(q[i], joint.upper) << joint.name;
  }
}

void ExpectMimicsFollow(const urdf::HandModel& model, const Eigen::VectorXd& q) {
  const Eigen::VectorXd full = model.FullPositions(q);
  for (size_t j = 0; j < model.joints().size(); ++j) {
    const auto& mimic = model.joints()[j].mimic;
    if (!mimic) continue;
    EXPECT_NEAR(full[j], mimic->multiplier * full[mimic->source] + mimic->offset, 1e-12);
  }
}

std::vector<Eigen::Vector3d> Tips(const urdf::HandModel& model, const Eigen::VectorXd& q) {
  const Eigen::VectorXd full = model.FullPositions(q);
  std::vector<Eigen::Vector3d> tips;
  for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
    tips.push_back(model.TipInPalm(f, full));
  }
  return tips;
}

/// Checks one hand solve: limits, mimic rules, reported tips equal the model's FK.
void ExpectConsistent(const urdf::HandModel& model, const Eigen::VectorXd& q,
                      const std::vector<Eigen::Vector3d>& targets,
                      const std::vector<FingerIkResult>& results) {
  ExpectWithinLimits(model, q);
  ExpectMimicsFollow(model, q);
  const std::vector<Eigen::Vector3d> tips = Tips(model, q);
  for (size_t f = 0; f < results.size(); ++f) {
    EXPECT_LT((results[f].tip_in_palm - tips[f]).norm(), 1e-9);
    EXPECT_NEAR(results[f].error_m, (tips[f] - targets[f]).norm(), 1e-9);
    EXPECT_EQ(results[f].status == IkStatus::kConverged,
              results[f].error_m <= IkOptions{}.tolerance_m);
  }
}

TEST(IkChain, MatchesModelKinematicsAndFiniteDifferences) {
  std::mt19937 rng(7);
  for (const urdf::HandModel& model : Hands()) {
    for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
      const FingerChain chain(model, f);
      EXPECT_EQ(chain.variables(), model.fingers()[f].variables) << model.name();
      for (int trial = 0; trial < 20; ++trial) {
        const Eigen::VectorXd q = RandomWithinLimits(model, rng);
        FingerVector local(chain.size());
        for (int k = 0; k < chain.size(); ++k) local[k] = q[chain.variables()[k]];
        FingerJacobian jacobian;
        const Eigen::Vector3d tip = chain.Tip(local, &jacobian);
        EXPECT_LT((tip - model.TipInPalm(f, model.FullPositions(q))).norm(), 1e-12);
        for (int k = 0; k < chain.size(); ++k) {
          constexpr double kH = 1e-6;
          FingerVector plus = local;
          FingerVector minus = local;
          plus[k] += kH;
          minus[k] -= kH;
          const Eigen::Vector3d numeric =
              (chain.Tip(plus, nullptr) - chain.Tip(minus, nullptr)) / (2 * kH);
          EXPECT_LT((jacobian.col(k) - numeric).norm(), 1e-7) << model.name() << " finger " << f;
        }
      }
    }
  }
}

TEST(IkRoundTrip, ColdStartReachesRandomReachableTargets) {
  std::mt19937 rng(11);
  for (const urdf::HandModel& model : Hands()) {
    HandIk ik(model);
    int converged = 0;
    int total = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const std::vector<Eigen::Vector3d> targets = Tips(model, RandomWithinLimits(model, rng));
      Eigen::VectorXd q = model.HomePositions();
      const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
      ExpectConsistent(model, q, targets, results);
      for (const FingerIkResult& result : results) {
        EXPECT_LT(result.error_m, kRoundTripTolerance) << model.name();
        converged += result.status == IkStatus::kConverged;
        ++total;
      }
    }
    EXPECT_EQ(converged, total) << model.name();
  }
}

TEST(IkRoundTrip, WarmStartTracksSmoothTrajectory) {
  std::mt19937 rng(13);
  std::normal_distribution<double> jitter(0.0, 0.02);
  for (const urdf::HandModel& model : Hands()) {
    HandIk ik(model);
    Eigen::VectorXd truth = RandomWithinLimits(model, rng);
    Eigen::VectorXd q = truth;
    std::vector<FingerIkResult> results;
    for (int frame = 0; frame < 200; ++frame) {
      for (Eigen::Index i = 0; i < truth.size(); ++i) truth[i] += jitter(rng);
      truth = model.Clamp(truth);
      const std::vector<Eigen::Vector3d> targets = Tips(model, truth);
      ik.SolveHand(targets, q, results);
      ExpectConsistent(model, q, targets, results);
      for (const FingerIkResult& result : results) {
        EXPECT_EQ(result.status, IkStatus::kConverged) << model.name() << " frame " << frame;
        EXPECT_LT(result.error_m, kRoundTripTolerance);
      }
    }
  }
}

/// Distance from `target` to the closest of the sampled reachable tips.
double SampledNearest(const Eigen::Vector3d& target, const std::vector<Eigen::Vector3d>& samples) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : samples) best = std::min(best, (p - target).norm());
  return best;
}

std::vector<Eigen::Vector3d> SampleTips(const urdf::HandModel& model, int f, int count,
                                        std::mt19937& rng) {
  const FingerChain chain(model, f);
  std::vector<Eigen::Vector3d> samples;
  for (int i = 0; i < count; ++i) {
    const Eigen::VectorXd q = RandomWithinLimits(model, rng);
    FingerVector local(chain.size());
    for (int k = 0; k < chain.size(); ++k) local[k] = q[chain.variables()[k]];
    samples.push_back(chain.Tip(local, nullptr));
  }
  return samples;
}

TEST(IkUnreachable, ClampsToNearestReachablePoint) {
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  for (const urdf::HandModel& model : Hands()) {
    HandIk ik(model);
    for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
      const std::vector<Eigen::Vector3d> samples = SampleTips(model, f, 20000, rng);
      for (int trial = 0; trial < 10; ++trial) {
        const Eigen::Vector3d direction =
            Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        // Far away: 1 m from the palm origin.
        const Eigen::Vector3d far = direction;
        Eigen::VectorXd q = model.HomePositions();
        const FingerIkResult result = ik.SolveFinger(f, far, q);
        ExpectWithinLimits(model, q);
        ExpectMimicsFollow(model, q);
        EXPECT_EQ(result.status, IkStatus::kClamped) << model.name() << " finger " << f;
        EXPECT_LE(result.error_m, SampledNearest(far, samples) + kNearestSlack)
            << model.name() << " finger " << f << " trial " << trial;
        EXPECT_LT((result.tip_in_palm - model.TipInPalm(f, model.FullPositions(q))).norm(), 1e-9);
        // Just outside: 3 mm beyond that nearest point toward the far target. If it is the
        // nearest point, no reachable point is closer than 3 mm to this target.
        const Eigen::Vector3d outside =
            result.tip_in_palm + 0.003 * (far - result.tip_in_palm).normalized();
        Eigen::VectorXd q_outside = model.HomePositions();
        const FingerIkResult near = ik.SolveFinger(f, outside, q_outside);
        ExpectWithinLimits(model, q_outside);
        EXPECT_EQ(near.status, IkStatus::kClamped) << model.name() << " finger " << f;
        // Within 10 µm: the solver stops within a few µm of the true nearest point, and
        // where exactly depends on the compiler's floating point (GCC -O3, clang -O1 ASan).
        EXPECT_GT(near.error_m, 0.003 - 1e-5) << model.name() << " finger " << f;
        EXPECT_LT(near.error_m, 0.003 + 1e-4) << model.name() << " finger " << f;
        EXPECT_LE(near.error_m, SampledNearest(outside, samples) + kNearestSlack);
      }
    }
  }
}

TEST(IkUnreachable, WarmStartStaysAtNearestPoint) {
  const urdf::HandModel model = Bh4();
  HandIk ik(model);
  Eigen::VectorXd q = model.HomePositions();
  const Eigen::Vector3d far(0.0, 0.0, 1.0);
  const FingerIkResult first = ik.SolveFinger(0, far, q);
  const Eigen::VectorXd settled = q;
  const FingerIkResult again = ik.SolveFinger(0, far, q);
  EXPECT_EQ(again.status, IkStatus::kClamped);
  EXPECT_LE(again.error_m, first.error_m + 1e-9);
  EXPECT_LT((q - settled).norm(), 1e-3);
}

TEST(IkUnreachable, MovingOutOfReachTargetTracksNearestPoint) {
  for (const urdf::HandModel& model : Hands()) {
    HandIk tracking(model);
    IkOptions always;
    always.restart_skip_m = 0.0;
    HandIk fresh(model, always);
    Eigen::VectorXd q = model.HomePositions();
    const Eigen::Vector3d home_tip = Tips(model, q)[0];
    for (int frame = 0; frame < 300; ++frame) {
      // 4 cm beyond the home tip, circling with a 3 cm radius: 0.6 mm a frame.
      const double angle = 0.02 * frame;
      const Eigen::Vector3d target =
          home_tip * 1.4 + 0.03 * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
      const FingerIkResult warm = tracking.SolveFinger(0, target, q);
      ExpectWithinLimits(model, q);
      Eigen::VectorXd cold = model.HomePositions();
      const FingerIkResult reference = fresh.SolveFinger(0, target, cold);
      EXPECT_EQ(warm.status, IkStatus::kClamped);
      EXPECT_LE(warm.error_m, reference.error_m + kNearestSlack) << model.name() << " " << frame;
    }
  }
}

TEST(IkInvalidTarget, NanAndInfinityKeepJointsAndReportClamped) {
  const urdf::HandModel model = Bh4();
  HandIk ik(model);
  std::mt19937 rng(19);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& target : {Eigen::Vector3d(nan, 0, 0.1), Eigen::Vector3d(0, inf, 0),
                                        Eigen::Vector3d(-inf, nan, nan)}) {
    const Eigen::VectorXd start = RandomWithinLimits(model, rng);
    Eigen::VectorXd q = start;
    const std::vector<FingerIkResult> results =
        ik.SolveHand(std::vector<Eigen::Vector3d>(model.fingers().size(), target), q);
    EXPECT_EQ(q, start);
    for (size_t f = 0; f < results.size(); ++f) {
      EXPECT_EQ(results[f].status, IkStatus::kClamped);
      EXPECT_TRUE(std::isinf(results[f].error_m));
      EXPECT_TRUE(results[f].tip_in_palm.allFinite());
      EXPECT_LT((results[f].tip_in_palm - Tips(model, q)[f]).norm(), 1e-12);
    }
  }
}

TEST(IkInvalidTarget, NonFiniteOrOutOfLimitStartIsRepaired) {
  const urdf::HandModel model = Bh4();
  HandIk ik(model);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(model.HomePositions().size(),
                                                std::numeric_limits<double>::quiet_NaN());
  q[0] = 50.0;
  const std::vector<Eigen::Vector3d> targets = Tips(model, model.HomePositions());
  const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
  ExpectConsistent(model, q, targets, results);
  for (const FingerIkResult& result : results) EXPECT_EQ(result.status, IkStatus::kConverged);
}

TEST(IkVariables, OnlyTheFingersOwnVariablesChange) {
  const urdf::HandModel model = Bh4();
  HandIk ik(model);
  std::mt19937 rng(23);
  for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
    const Eigen::VectorXd start = RandomWithinLimits(model, rng);
    Eigen::VectorXd q = start;
    const Eigen::Vector3d target = Tips(model, RandomWithinLimits(model, rng))[f];
    EXPECT_EQ(ik.SolveFinger(f, target, q).status, IkStatus::kConverged);
    const std::vector<int>& own = model.fingers()[f].variables;
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      if (std::find(own.begin(), own.end(), i) == own.end()) {
        EXPECT_EQ(q[i], start[i]);
      }
    }
    EXPECT_NE(q, start);
  }
}

// Two fingers sharing a wrist joint, with prismatic, continuous and mimic joints
// (negative multiplier, offset, tilted axis).
constexpr char kOddHand[] = R"(<robot name="odd">
  <link name="palm"/> <link name="hub"/>
  <link name="a1"/> <link name="a2"/> <link name="a3"/> <link name="a_tip"/>
  <link name="b1"/> <link name="b2"/> <link name="b3"/> <link name="b_tip"/>
  <joint name="wrist_roll" type="revolute"><parent link="palm"/><child link="hub"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="a_pitch" type="revolute"><parent link="hub"/><child link="a1"/>
    <origin xyz="0.03 0.01 0" rpy="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="a_slide" type="prismatic"><parent link="a1"/><child link="a2"/>
    <origin xyz="0.03 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.02" effort="1" velocity="1"/></joint>
  <joint name="a_spin" type="continuous"><parent link="a2"/><child link="a3"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="a_tip_joint" type="fixed"><parent link="a3"/><child link="a_tip"/>
    <origin xyz="0.02 0 0.01"/></joint>
  <joint name="b_pitch" type="revolute"><parent link="hub"/><child link="b1"/>
    <origin xyz="0.03 -0.01 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="b_mid" type="revolute"><parent link="b1"/><child link="b2"/>
    <origin xyz="0.04 0 0" rpy="0 0 0.3"/><axis xyz="0 0.6 0.8"/><limit lower="-0.5" upper="1.2" effort="1" velocity="1"/></joint>
  <joint name="b_dist" type="revolute"><parent link="b2"/><child link="b3"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="b_mid" multiplier="-0.5" offset="0.1"/></joint>
  <joint name="b_tip_joint" type="fixed"><parent link="b3"/><child link="b_tip"/>
    <origin xyz="0.015 0 0"/></joint>
</robot>)";

urdf::HandModel OddHand() {
  return urdf::HandModel::FromString(kOddHand, {{"a", "a_tip"}, {"b", "b_tip"}});
}

TEST(IkOddHand, PrismaticContinuousAndMimicJointsRoundTrip) {
  const urdf::HandModel model = OddHand();
  HandIk ik(model);
  std::mt19937 rng(29);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<Eigen::Vector3d> targets = Tips(model, RandomWithinLimits(model, rng));
    for (int f = 0; f < 2; ++f) {
      Eigen::VectorXd q = model.HomePositions();
      const FingerIkResult result = ik.SolveFinger(f, targets[f], q);
      ExpectWithinLimits(model, q);
      ExpectMimicsFollow(model, q);
      EXPECT_EQ(result.status, IkStatus::kConverged) << "finger " << f << " trial " << trial;
      EXPECT_LT((Tips(model, q)[f] - targets[f]).norm(), kRoundTripTolerance);
    }
  }
}

TEST(IkOddHand, SharedVariableIsSolvedForBothFingersInSolveHand) {
  const urdf::HandModel model = OddHand();
  HandIk ik(model);
  const int wrist = model.joints()[model.JointIndex("wrist_roll")].independent_index;
  ASSERT_GE(wrist, 0);
  std::mt19937 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<Eigen::Vector3d> targets = Tips(model, RandomWithinLimits(model, rng));
    Eigen::VectorXd q = model.HomePositions();
    const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
    ExpectConsistent(model, q, targets, results);
    EXPECT_EQ(results[0].status, IkStatus::kConverged);
    // Finger b alone may move the shared wrist and then reaches its target.
    Eigen::VectorXd alone = model.HomePositions();
    EXPECT_EQ(ik.SolveFinger(1, targets[1], alone).status, IkStatus::kConverged);
  }
  // Targets from one configuration are reachable together: both fingers converge, the
  // shared wrist serving both tasks at once (one least-squares problem).
  Eigen::VectorXd q = model.HomePositions();
  const std::vector<Eigen::Vector3d> targets = Tips(model, RandomWithinLimits(model, rng));
  const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
  ExpectConsistent(model, q, targets, results);
  EXPECT_EQ(results[0].status, IkStatus::kConverged);
  EXPECT_EQ(results[1].status, IkStatus::kConverged);
}

TEST(IkPreconditions, MisuseThrowsInvalidArgument) {
  const urdf::HandModel model = Bh4();
  HandIk ik(model);
  Eigen::VectorXd q = model.HomePositions();
  const Eigen::Vector3d target(0.1, 0.0, 0.05);
  EXPECT_THROW(ik.SolveFinger(-1, target, q), std::invalid_argument);
  EXPECT_THROW(ik.SolveFinger(static_cast<int>(model.fingers().size()), target, q),
               std::invalid_argument);
  Eigen::VectorXd wrong = Eigen::VectorXd::Zero(q.size() + 1);
  EXPECT_THROW(ik.SolveFinger(0, target, wrong), std::invalid_argument);
  EXPECT_THROW(ik.SolveHand(std::vector<Eigen::Vector3d>(model.fingers().size(), target), wrong),
               std::invalid_argument);
  EXPECT_THROW(ik.SolveHand(std::vector<Eigen::Vector3d>(1, target), q), std::invalid_argument);
  EXPECT_EQ(q, model.HomePositions());
  const auto with = [](auto change) {
    IkOptions options;
    change(options);
    return options;
  };
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.max_iterations = 0; })),
               std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.tolerance_m = 0; })), std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.damping = -1; })), std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.max_step_rad = 0; })),
               std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.stall_m = -1; })), std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.restarts = -1; })), std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.restarts = 65; })), std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.seed_samples = -1; })),
               std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.restart_skip_m = -1; })),
               std::invalid_argument);
  EXPECT_THROW(HandIk(model, with([](IkOptions& o) { o.residual_damping = -1; })),
               std::invalid_argument);
  EXPECT_THROW(FingerChain(model, 99), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
