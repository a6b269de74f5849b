#include <gtest/gtest.h>

#include <stdexcept>

#include "grasp/hand_collision.h"
#include "urdf/hand_model.h"

namespace teleop::grasp {
namespace {

class ContactTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = TELEOP_SOURCE_DIR "/urdf/bh4.urdf";
    model_ = std::make_unique<urdf::HandModel>(
        urdf::HandModel::FromFile(path, urdf::HandModel::DefaultFingers()));
    hand_ = HandCollision::FromFile(path, *model_);
    home_ = model_->LinkPosesInRoot(model_->FullPositions(model_->HomePositions()));
    index_tip_ = model_->LinkIndex("index_tip");
  }
  // A sphere of radius 1 cm whose surface is `gap_m` beyond the index fingertip's sphere,
  // along the palm's -z (away from the palm's back).
  Object SphereNearIndexTip(double gap_m) const {
    Object o;
    o.radius_m = 0.01;
    const double tip_r = hand_->TipRadius(index_tip_);
    o.palm_from_object.translation() =
        home_[index_tip_].translation() - (tip_r + o.radius_m + gap_m) * Eigen::Vector3d::UnitZ();
    return o;
  }
  std::unique_ptr<urdf::HandModel> model_;
  std::shared_ptr<const HandCollision> hand_;
  std::vector<Eigen::Isometry3d> home_;
  int index_tip_ = -1;
};

TEST_F(ContactTest, LoadsTheBh4CollisionPrimitives) {
  EXPECT_EQ(hand_->shape_count(), 21);  // every <collision> of bh4.urdf is a primitive
  EXPECT_EQ(hand_->mesh_count(), 0);
  EXPECT_DOUBLE_EQ(hand_->TipRadius(index_tip_), 0.008);
}

TEST_F(ContactTest, ATipWithinTheMarginIsInContactOnTheSurface) {
  const Object o = SphereNearIndexTip(0.0005);
  const std::vector<HandContact> contacts = ContactFinder(hand_, {o}, 0.001).Find(home_);
  ASSERT_FALSE(contacts.empty());
  const HandContact* tip = nullptr;
  for (const HandContact& c : contacts) {
    if (c.link == index_tip_) tip = &c;
  }
  ASSERT_NE(tip, nullptr);
  EXPECT_NEAR(tip->depth_m, -0.0005, 1e-6);
  const Eigen::Vector3d expected =
      o.palm_from_object.translation() + o.radius_m * Eigen::Vector3d::UnitZ();
  EXPECT_LT((tip->point_m - expected).norm(), 1e-5);
  EXPECT_LT((tip->normal - Eigen::Vector3d::UnitZ()).norm(), 1e-3);
  // 2 mm away is outside the 1 mm margin: nothing.
  EXPECT_TRUE(ContactFinder(hand_, {SphereNearIndexTip(0.002)}, 0.001).Find(home_).empty());
}

TEST_F(ContactTest, PenetrationDepthIsMeasured) {
  const std::vector<HandContact> contacts =
      ContactFinder(hand_, {SphereNearIndexTip(-0.003)}).Find(home_);
  bool found = false;
  for (const HandContact& c : contacts) {
    if (c.link != index_tip_) continue;
    found = true;
    EXPECT_NEAR(c.depth_m, 0.003, 2e-4);
  }
  EXPECT_TRUE(found);
}

TEST_F(ContactTest, RefusesBadInput) {
  EXPECT_THROW(ContactFinder(nullptr, {}), std::invalid_argument);
  EXPECT_THROW(ContactFinder(hand_, {}, -0.001), std::invalid_argument);
  Object bad;
  bad.radius_m = -1;
  EXPECT_THROW(ContactFinder(hand_, {bad}), std::invalid_argument);
  EXPECT_THROW(HandCollision::FromString("<robot", *model_), std::runtime_error);
  EXPECT_THROW(HandCollision::FromFile("/nonexistent.urdf", *model_), std::runtime_error);
}

}  // namespace
}  // namespace teleop::grasp
