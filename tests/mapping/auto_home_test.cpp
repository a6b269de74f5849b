#include "mapping/auto_home.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "mapping/palm_frame.h"
#include "mapping/safety.h"
#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {
namespace {

/// The synthetic operator's still fingertips (human palm frame, m): thumb, index, middle, ring.
const std::vector<Eigen::Vector3d> kRest = {
    {0.055, 0.080, -0.012}, {0.110, 0.028, 0.0}, {0.118, 0.0, 0.002}, {0.108, -0.028, 0.0}};

urdf::HandModel Load(const std::string& path, const std::vector<urdf::FingerSpec>& fingers) {
  return urdf::HandModel::FromFile(path, fingers);
}

urdf::HandModel Bh4() {
  return Load(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", urdf::HandModel::DefaultFingers());
}

urdf::HandModel Ability() {
  return Load(std::string(TELEOP_TEST_DATA_DIR) + "/ability_hand/ability_hand_right.urdf",
              urdf::HandModel::DefaultFingers());
}

urdf::HandModel Shadow() {
  return Load(std::string(TELEOP_TEST_DATA_DIR) + "/shadow_hand/shadow_hand_right.urdf",
              {{"thumb", "thtip"}, {"index", "fftip"}, {"middle", "mftip"}, {"ring", "rftip"}});
}

/// Input for `model` with the default mapping (k = robot length / human length, R_RH = I).
AutoHomeInput InputFor(const urdf::HandModel& model) {
  AutoHomeInput input;
  input.start_tips_h = kRest;
  const double human[] = {0.060, 0.075, 0.080, 0.075};
  for (int i = 0; i < 4; ++i) {
    input.observed.push_back(true);
    input.k.push_back(model.FingerLength(i) / human[i]);
  }
  input.base = model.HomePositions();
  return input;
}

Eigen::Vector3d Tip(const urdf::HandModel& model, int finger, const Eigen::VectorXd& q) {
  return model.TipInPalm(finger, model.FullPositions(q));
}

/// Where the mapped thumb and index targets end when the human tips close to `gap_m` apart
/// along the line between them (worked out here from FK and the mapping formula).
double MappedPinchGap(const urdf::HandModel& model, const AutoHomeInput& input,
                      const Eigen::VectorXd& home, double gap_m) {
  const Eigen::Vector3d d = input.start_tips_h[1] - input.start_tips_h[0];
  const Eigen::Vector3d closing = 0.5 * (d.norm() - gap_m) * d.normalized();
  const Eigen::Vector3d thumb = Tip(model, 0, home) + input.k[0] * closing;
  const Eigen::Vector3d index = Tip(model, 1, home) - input.k[1] * closing;
  return (thumb - index).norm();
}

// From the URDF home the mapped targets of the closing pinch stay far apart; from the chosen
// pose the pinch assist closes it (the gap its meeting point leaves is under the 15 mm
// threshold), and the pinch starts open.
void ExpectAssistedPinchCloses(const urdf::HandModel& model) {
  const AutoHomeInput input = InputFor(model);
  ASSERT_GT(MappedPinchGap(model, input, input.base, 0.02), 0.01) << model.name();
  const AutoHomeResult r = ChooseAutoHome(model, input);
  EXPECT_LT(r.assisted_pinch_m, 0.01) << model.name();
  EXPECT_NEAR(r.pinch_distance_m, MappedPinchGap(model, input, r.home, 0.02), 1e-9);
  EXPECT_GT((Tip(model, 0, r.home) - Tip(model, 1, r.home)).norm(), 0.015) << model.name();
  EXPECT_TRUE(model.LimitProblem(r.home).empty()) << model.LimitProblem(r.home);
}

TEST(AutoHome, AssistedPinchClosesOnTheBh4) { ExpectAssistedPinchCloses(Bh4()); }

// The Shadow's wrist lies on every finger's chain.
TEST(AutoHome, AssistedPinchClosesOnTheShadow) { ExpectAssistedPinchCloses(Shadow()); }

// The Inspire (0.5 rad/s joints, one-joint index) with its R_RH: the press along the mapped
// axis needs the index nearly straight, the pinch needs it bent toward the thumb. Scored
// with the velocity limits, the chosen pose does both within the operator's motion time.
TEST(AutoHome, InspireScoresPressAndPinchWithinTheVelocityLimits) {
  const urdf::HandModel model =
      Load(std::string(TELEOP_TEST_DATA_DIR) + "/inspire_hand/inspire_hand_right.urdf",
           urdf::HandModel::DefaultFingers());
  AutoHomeInput input = InputFor(model);
  input.robot_from_human = RotationFromRpy(-1.4223, -1.5401, 1.4223);
  input.scene.button.push_axis = input.robot_from_human * -Eigen::Vector3d::UnitZ();
  input.velocity_limits = JointLimiter(model, {}).velocity_limits();
  const AutoHomeResult r = ChooseAutoHome(model, input);
  EXPECT_GE(r.press_depth_m, input.scene.button.threshold_m);
  EXPECT_LT(r.assisted_pinch_m, input.scene.pinch.threshold_m);
  EXPECT_TRUE(model.LimitProblem(r.home).empty()) << model.LimitProblem(r.home);
  std::printf("inspire: press depth %.1f mm, assisted pinch %.1f mm, %d evaluations\n",
              r.press_depth_m * 1e3, r.assisted_pinch_m * 1e3, r.evaluations);
}

TEST(AutoHome, StaysWithinEveryLimitMimicFollowersIncluded) {
  const urdf::HandModel model = Ability();
  const AutoHomeResult r = ChooseAutoHome(model, InputFor(model));
  const Eigen::VectorXd full = model.FullPositions(r.home);
  int followers = 0;
  for (const urdf::Joint& joint : model.joints()) {
    if (joint.type == urdf::JointType::kFixed) continue;
    const int j = &joint - model.joints().data();
    double q = full[j];
    if (joint.mimic) {  // the follower's position worked out from its URDF rule
      ++followers;
      q = joint.mimic->multiplier * full[joint.mimic->source] + joint.mimic->offset;
      EXPECT_NEAR(q, full[j], 1e-12) << joint.name;
    }
    EXPECT_GE(q, joint.lower - 1e-12) << joint.name;
    EXPECT_LE(q, joint.upper + 1e-12) << joint.name;
  }
  EXPECT_EQ(followers, 4);  // index..pinky q2, whose rule exceeds their 2.6586 rad limit
}

TEST(AutoHome, DeterministicAndBounded) {
  const urdf::HandModel model = Bh4();
  const AutoHomeInput input = InputFor(model);
  AutoHomeOptions small;
  small.max_evaluations = 60;
  const AutoHomeResult a = ChooseAutoHome(model, input, small);
  const AutoHomeResult b = ChooseAutoHome(model, input, small);
  EXPECT_EQ(a.home, b.home);
  EXPECT_LE(a.evaluations, 60);
}

TEST(AutoHome, LockedJointsKeepTheirBaseValue) {
  const urdf::HandModel model = Shadow();
  AutoHomeInput input = InputFor(model);
  for (const char* name : {"WRJ1", "WRJ2"})
    input.ik.locked_variables.push_back(model.joints()[model.JointIndex(name)].independent_index);
  input.base[input.ik.locked_variables[0]] = 0.1;
  AutoHomeOptions small;
  small.max_evaluations = 200;
  const AutoHomeResult r = ChooseAutoHome(model, input, small);
  EXPECT_EQ(r.home[input.ik.locked_variables[0]], 0.1);
  EXPECT_EQ(r.home[input.ik.locked_variables[1]], input.base[input.ik.locked_variables[1]]);
  EXPECT_GT((r.home - input.base).norm(), 0.1);  // the fingers did move
}

TEST(AutoHome, RefusesBadInput) {
  const urdf::HandModel model = Bh4();
  AutoHomeInput input = InputFor(model);
  AutoHomeInput short_tips = input;
  short_tips.start_tips_h.pop_back();
  EXPECT_THROW(ChooseAutoHome(model, short_tips), std::invalid_argument);
  AutoHomeInput bad_k = input;
  bad_k.k[1] = 0.0;
  EXPECT_THROW(ChooseAutoHome(model, bad_k), std::invalid_argument);
  AutoHomeInput bad_base = input;
  bad_base.base.resize(2);
  EXPECT_THROW(ChooseAutoHome(model, bad_base), std::invalid_argument);
  AutoHomeOptions bad;
  bad.press_m = 0.0;
  EXPECT_THROW(ChooseAutoHome(model, input, bad), std::invalid_argument);
}

/// robot.home "auto" in the mapper: initialization installs the chosen pose, the scene is
/// placed from it, and the operator's closing pinch then closes the robot's.
TEST(MapperAutoHome, InitializationChoosesThePoseAndThePinchCloses) {
  const urdf::HandModel model = Bh4();
  MapperOptions o;
  o.filter.enabled = false;
  o.auto_home = true;
  TeleopMapper mapper(model, o);
  ASSERT_EQ(mapper.auto_home().home.size(), 0);
  int64_t frame = 0;
  auto observe = [&](const std::vector<Eigen::Vector3d>& tips) {
    HandObservation obs;
    obs.stamp_ns = frame++ * 33333333;
    for (const auto& t : tips) obs.tips.push_back({true, t});
    return mapper.Update(obs);
  };
  mapper.StartInitialization();
  MapperOutput out;
  for (int i = 0; i < o.init.frames; ++i) out = observe(kRest);
  ASSERT_TRUE(out.hand.initialized);
  const Eigen::VectorXd home = mapper.options().home;
  EXPECT_EQ(home, mapper.auto_home().home);
  EXPECT_GT((home - model.HomePositions()).norm(), 0.1);
  std::printf("auto home chosen in %.1f ms\n", mapper.auto_home_ms());
  const ButtonGeometry& b = mapper.scene().button();
  EXPECT_LT((b.top_center_m - (Tip(model, 1, home) + o.scene.button.offset_m * b.push_axis)).norm(),
            1e-12);
  for (int i = 0; i < 60 && !out.hand.hold_reason.empty(); ++i) out = observe(kRest);
  ASSERT_TRUE(out.hand.hold_reason.empty()) << out.hand.hold_reason;
  EXPECT_TRUE(out.positions.isApprox(home));
  // The human thumb and index close along the line between them to 20 mm apart.
  const Eigen::Vector3d d = kRest[1] - kRest[0];
  const Eigen::Vector3d closing = 0.5 * (d.norm() - 0.02) * d.normalized();
  bool closed = false;
  for (int i = 1; i <= 60; ++i) {
    std::vector<Eigen::Vector3d> tips = kRest;
    const double level = std::min(1.0, i / 30.0);
    tips[0] += level * closing;
    tips[1] -= level * closing;
    out = observe(tips);
    EXPECT_EQ(out.limit_violations, 0);
    closed = closed || out.scene.pinch.closed;
  }
  EXPECT_TRUE(closed) << out.scene.pinch.distance_m;
}

// A saved automatic pose (GET config: robot.auto_home copied into robot.home, with
// scene.pinch.assist true and scene.button.push_axis "mapped", as GET reports them under
// "auto") behaves as "auto" did: the same button, the same joints frame by frame.
TEST(MapperAutoHome, SavedPoseWithItsAidsBehavesTheSame) {
  const urdf::HandModel model = Bh4();
  MapperOptions o;
  o.filter.enabled = false;
  o.robot_from_human = RotationFromRpy(0.0, 0.3, 0.1);
  o.auto_home = true;
  TeleopMapper automatic(model, o);
  int64_t frame = 0;
  std::vector<HandObservation> frames;
  auto add = [&](const std::vector<Eigen::Vector3d>& tips) {
    HandObservation obs;
    obs.stamp_ns = frame++ * 33333333;
    for (const auto& t : tips) obs.tips.push_back({true, t});
    frames.push_back(obs);
  };
  for (int i = 0; i < o.init.frames + 60; ++i) add(kRest);  // initialize, then settle at home
  const Eigen::Vector3d d = kRest[1] - kRest[0];
  const Eigen::Vector3d closing = 0.5 * (d.norm() - 0.02) * d.normalized();
  for (int i = 1; i <= 40; ++i) {
    std::vector<Eigen::Vector3d> tips = kRest;
    tips[0] += std::min(1.0, i / 20.0) * closing;
    tips[1] -= std::min(1.0, i / 20.0) * closing;
    add(tips);
  }
  automatic.StartInitialization();
  std::vector<MapperOutput> expected;
  for (const auto& obs : frames) expected.push_back(automatic.Update(obs));
  MapperOptions saved = o;
  saved.auto_home = false;
  saved.home = automatic.options().home;
  saved.pinch_assist = true;
  saved.mapped_push_axis = true;
  TeleopMapper copy(model, saved);
  EXPECT_LT((copy.scene().button().top_center_m - automatic.scene().button().top_center_m).norm(),
            1e-12);
  EXPECT_LT((copy.scene().button().push_axis - automatic.scene().button().push_axis).norm(), 1e-12);
  copy.StartInitialization();
  const size_t moving = static_cast<size_t>(o.init.frames + 60);
  bool closed = false;
  for (size_t i = 0; i < frames.size(); ++i) {
    const MapperOutput out = copy.Update(frames[i]);
    if (i < moving) continue;  // "auto" returns from the URDF home, the copy starts there
    EXPECT_TRUE(out.positions.isApprox(expected[i].positions, 1e-9)) << "frame " << i;
    closed = closed || out.scene.pinch.closed;
  }
  EXPECT_TRUE(closed);
  // Without the aids the same pose places the button along the index's flexion instead.
  saved.pinch_assist = saved.mapped_push_axis = false;
  const TeleopMapper plain(model, saved);
  EXPECT_GT((plain.scene().button().push_axis - automatic.scene().button().push_axis).norm(), 0.05);
}

}  // namespace
}  // namespace teleop::mapping
