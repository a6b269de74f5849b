#include "grasp/link_stop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace teleop::grasp {
namespace {

constexpr double kMargin = 0.001;

// tests/data/grasp/planar_finger.urdf: joint_1 at the origin and joint_2 at x = 50 mm turn
// about z; link_1's collision box is 10 mm thick, so its top face is the line 5 mm above
// its axis. The 20 mm box object spans x 20..40 mm and y 10..30 mm: as joint_1 turns up
// (+z), its bottom corner edge (40, 10) mm is the first point to meet link_1's top face.
class LinkStopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = TELEOP_TEST_DATA_DIR "/grasp/planar_finger.urdf";
    model_ =
        std::make_unique<urdf::HandModel>(urdf::HandModel::FromFile(path, {{"finger", "tip"}}));
    hand_ = HandCollision::FromFile(path, *model_);
    box_.shape = ShapeType::kBox;
    box_.box_size_m = {0.02, 0.02, 0.02};
    box_.palm_from_object.translation() = Eigen::Vector3d(0.03, 0.02, 0.0);
  }
  // Depth of each link at independent positions q (-infinity: no contact).
  std::vector<double> Depths(const Eigen::VectorXd& q) const {
    const std::vector<char> all(model_->links().size(), 1);
    return ContactFinder(hand_, {box_}, kMargin)
        .LinkDepths(model_->LinkPosesInRoot(model_->FullPositions(q)), all);
  }
  // The joint_1 angle at which the corner (40, 10) mm is `depth_m` below link_1's top face:
  // the corner's distance from joint_1's line along the face normal (-sin t, cos t) is
  // -0.04 sin t + 0.01 cos t = 0.005 - depth_m, i.e. R cos(t + phi) with R = |(0.04, 0.01)|.
  static double AngleAtDepth(double depth_m) {
    const double r = std::hypot(0.04, 0.01), phi = std::atan2(0.04, 0.01);
    return std::acos((0.005 - depth_m) / r) - phi;
  }
  std::unique_ptr<urdf::HandModel> model_;
  std::shared_ptr<const HandCollision> hand_;
  Object box_;
};

TEST_F(LinkStopTest, StopsAMiddleLinkAtTheBoxWhereWorkedOutByHand) {
  const Eigen::VectorXd from = Eigen::Vector2d(0.0, 0.0), to = Eigen::Vector2d(0.6, -1.2);
  const int link_1 = model_->LinkIndex("link_1"), tip = model_->LinkIndex("tip");
  // The IK's pose pushes link_1 deep into the box while the tip stays clear of it, so a
  // fingertip-only projection would leave it there.
  const std::vector<double> before = Depths(to);
  EXPECT_GT(before[link_1], 0.005);
  EXPECT_EQ(before[tip], -std::numeric_limits<double>::infinity());
  const Eigen::Vector3d tip_at = model_->TipInPalm(0, model_->FullPositions(to));
  EXPECT_GT(ClosestSurfacePoint(box_, tip_at).signed_distance_m, 0.005);

  const LinkStopResult r = LinkStop(*model_, hand_, {box_}, kMargin).Apply(from, to);
  const double stop = AngleAtDepth(kMargin);  // 0.147812 rad
  EXPECT_NEAR(stop, 0.147812, 1e-6);
  EXPECT_LE(r.positions[0], stop + 1e-9);
  EXPECT_GE(r.positions[0], stop - 0.6 / 1024 - 1e-9);        // 10 halvings of the 0.6 rad step
  EXPECT_GT(r.positions[0], AngleAtDepth(0.0));               // in contact, within the margin
  EXPECT_NEAR(r.positions[1], -2.0 * r.positions[0], 1e-12);  // on the segment
  EXPECT_NEAR(r.fraction[0], r.positions[0] / 0.6, 1e-12);
  for (double d : Depths(r.positions)) EXPECT_LE(d, kMargin + 1e-9);
  // Contacts as the frame loop finds them: link_1 touches within the margin.
  bool link_1_touches = false;
  for (const HandContact& c :
       ContactFinder(hand_, {box_}, kMargin)
           .Find(model_->LinkPosesInRoot(model_->FullPositions(r.positions)))) {
    EXPECT_LE(c.depth_m, kMargin + 1e-6);
    link_1_touches = link_1_touches || c.link == link_1;
  }
  EXPECT_TRUE(link_1_touches);
}

TEST_F(LinkStopTest, NothingChangesWithoutObjectsOrAwayFromThem) {
  const Eigen::VectorXd from = Eigen::Vector2d(0.0, 0.0), to = Eigen::Vector2d(0.6, -1.2);
  const LinkStopResult none = LinkStop(*model_, hand_, {}, kMargin).Apply(from, to);
  EXPECT_EQ(none.positions, to);
  EXPECT_EQ(none.poses_checked, 0);
  Object far = box_;
  far.palm_from_object.translation() = Eigen::Vector3d(0.2, 0.2, 0.0);
  const LinkStopResult away = LinkStop(*model_, hand_, {far}, kMargin).Apply(from, to);
  EXPECT_EQ(away.positions, to);
  EXPECT_EQ(away.fraction[0], 1.0);
  EXPECT_EQ(away.poses_checked, 1);
}

TEST_F(LinkStopTest, ChecksThePoseTheLimiterReaches) {
  // The robot reaches half of each commanded step: the stop lets the command go twice as
  // far, so that the reached pose stops at the box.
  const Eigen::VectorXd from = Eigen::Vector2d(0.0, 0.0), to = Eigen::Vector2d(0.6, -1.2);
  const ReachFunction half = [&](const Eigen::VectorXd& q) -> Eigen::VectorXd {
    return from + 0.5 * (q - from);
  };
  const LinkStopResult r = LinkStop(*model_, hand_, {box_}, kMargin).Apply(from, to, half);
  const double reached = half(r.positions)[0];
  EXPECT_LE(reached, AngleAtDepth(kMargin) + 1e-9);
  EXPECT_GE(reached, AngleAtDepth(kMargin) - 0.3 / 1024 - 1e-9);
}

TEST_F(LinkStopTest, ALinkAlreadyInsideMayMoveOutButNoDeeper) {
  const Eigen::VectorXd inside = Eigen::Vector2d(0.2, 0.0);  // link_1 ~2.2 mm deep
  ASSERT_GT(Depths(inside)[model_->LinkIndex("link_1")], 0.002);
  const LinkStop stop(*model_, hand_, {box_}, kMargin);
  const Eigen::VectorXd out = Eigen::Vector2d(0.0, 0.0);
  EXPECT_EQ(stop.Apply(inside, out).positions, out);
  const LinkStopResult deeper = stop.Apply(inside, Eigen::Vector2d(0.4, 0.0));
  EXPECT_GE(deeper.positions[0], 0.2);
  EXPECT_LE(deeper.positions[0], 0.2 + 0.2 / 1024 + 1e-12);
}

TEST_F(LinkStopTest, GroupsTheJointsByTheLinksTheyMove) {
  const std::string bh4 = TELEOP_SOURCE_DIR "/urdf/bh4.urdf";
  const urdf::HandModel model = urdf::HandModel::FromFile(bh4, urdf::HandModel::DefaultFingers());
  const LinkStop stop(model, HandCollision::FromFile(bh4, model), {box_}, kMargin);
  for (size_t f = 0; f < model.fingers().size(); ++f) {
    for (int v : model.fingers()[f].variables) {
      for (size_t g = 0; g < model.fingers().size(); ++g) {
        const int other = model.fingers()[g].variables[0];
        EXPECT_EQ(stop.group_of_variable()[v] == stop.group_of_variable()[other], f == g);
      }
    }
  }
}

TEST_F(LinkStopTest, RefusesBadInput) {
  EXPECT_THROW(LinkStop(*model_, nullptr, {box_}, kMargin), std::invalid_argument);
  EXPECT_THROW(LinkStop(*model_, hand_, {box_}, -0.001), std::invalid_argument);
  EXPECT_THROW(LinkStop(*model_, hand_, {box_}, kMargin, {0}), std::invalid_argument);
  Object bad = box_;
  bad.box_size_m.x() = 0;
  EXPECT_THROW(LinkStop(*model_, hand_, {bad}, kMargin), std::invalid_argument);
  const LinkStop stop(*model_, hand_, {box_}, kMargin);
  EXPECT_THROW(stop.Apply(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(2)),
               std::invalid_argument);
}

}  // namespace
}  // namespace teleop::grasp
