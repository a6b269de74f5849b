#include <gtest/gtest.h>

#include <stdexcept>

#include "grasp/hand_collision.h"
#include "mapping/scene.h"
#include "mapping_fixture.h"

namespace teleop::mapping {
namespace {

class ObjectScene : public MapperFixture {
 protected:
  Eigen::Vector3d HomeTip(const std::string& finger) const {
    return model_.TipInPalm(model_.FingerIndex(finger),
                            model_.FullPositions(model_.HomePositions()));
  }
  // A sphere of radius 15 mm under the index tip (palm -z), its top 5 mm below the tip ball
  // of radius 8 mm (bh4.urdf's index_tip collision sphere).
  ObjectOptions SphereUnderIndex() const {
    ObjectOptions o;
    o.object.radius_m = 0.015;
    o.center_m = HomeTip("index") - Eigen::Vector3d(0, 0, 0.008 + 0.015 + 0.005);
    return o;
  }
};

TEST_F(ObjectScene, ObjectsArePlacedBetweenTheHomeFingertips) {
  SceneOptions options;
  ObjectOptions o;
  o.offset_m = {0, 0, -0.03};
  options.objects = {o};
  const Scene scene(model_, options);
  const Eigen::Vector3d expected =
      (HomeTip("thumb") + HomeTip("index") + HomeTip("middle")) / 3.0 + o.offset_m;
  ASSERT_EQ(scene.geometry()->objects.size(), 1u);
  EXPECT_TRUE(
      scene.geometry()->objects[0].palm_from_object.translation().isApprox(expected, 1e-12));
  EXPECT_DOUBLE_EQ(scene.geometry()->objects[0].friction, 0.5);
  EXPECT_DOUBLE_EQ(scene.geometry()->contact_margin_m, 0.001);
}

TEST_F(ObjectScene, ATargetInsideMovesOutToTheSurfaceAndKeepsItsSqueeze) {
  SceneOptions options;
  ObjectOptions o;
  o.object.radius_m = 0.02;
  o.center_m = Eigen::Vector3d(0.15, 0, -0.03);
  options.objects = {o};
  const Scene scene(model_, options);
  // 1 cm above the centre: the 8 mm tip ball would be 18 mm deep.
  SurfaceTarget s = scene.ConstrainToSurface({0.15, 0, -0.02}, 0.008);
  EXPECT_TRUE(s.target_m.isApprox(Eigen::Vector3d(0.15, 0, -0.002), 1e-12));
  EXPECT_NEAR(s.squeeze_m, 0.018, 1e-12);
  EXPECT_EQ(s.object, 0);
  s = scene.ConstrainToSurface({0.15, 0, 0.0}, 0.008);  // 2 mm clear: untouched
  EXPECT_TRUE(s.target_m.isApprox(Eigen::Vector3d(0.15, 0, 0.0), 1e-12));
  EXPECT_EQ(s.squeeze_m, 0.0);
  EXPECT_EQ(s.object, -1);
}

TEST_F(ObjectScene, TheMapperStopsTheTipAtTheSurfaceAndReportsTheSqueeze) {
  MapperOptions options = Options();
  options.scene.objects = {SphereUnderIndex()};
  options.tip_radius_m = {0.008, 0.008, 0.008, 0.008};
  TeleopMapper mapper(model_, options);
  Initialize(mapper);
  const int index = model_.FingerIndex("index");
  const double k = mapper.k()[index];
  // The operator's index goes 15 mm (robot scale) down: 10 mm into the object.
  MapperOutput out;
  for (int i = 0; i < 40; ++i) out = mapper.Update(Observe(Moved(index, {0, 0, -0.015 / k})));
  const FingerStatus& f = out.fingers[index];
  const Eigen::Vector3d centre = *SphereUnderIndex().center_m;
  EXPECT_NEAR(f.squeeze_m, 0.010, 1e-9);
  EXPECT_NEAR((f.target_in_palm - centre).norm(), 0.013, 1e-9);  // the operator's target
  EXPECT_NEAR((f.tip_in_palm - centre).norm(), 0.023, 5e-4);     // the robot's tip: on it
  EXPECT_EQ(out.fingers[model_.FingerIndex("middle")].squeeze_m, 0.0);
}

// Deepest penetration (m) of any link of the hand into `object` at `positions`.
double DeepestLink(const urdf::HandModel& model,
                   const std::shared_ptr<const grasp::HandCollision>& collision,
                   const grasp::Object& object, const Eigen::VectorXd& positions) {
  double deepest = -1.0;
  for (const grasp::HandContact& c :
       grasp::ContactFinder(collision, {object})
           .Find(model.LinkPosesInRoot(model.FullPositions(positions))))
    deepest = std::max(deepest, c.depth_m);
  return deepest;
}

TEST_F(ObjectScene, LinksBehindTheTipStopAtContact) {
  const auto collision = grasp::HandCollision::FromFile(TELEOP_SOURCE_DIR "/urdf/bh4.urdf", model_);
  // A 20 mm box 3 mm under the index proximal link (radius 10 mm, x 50..100 mm, y 30 mm):
  // flexing the index to reach 30 mm down takes the proximal link into it, while the tip
  // target (x ~160 mm) stays far from it.
  ObjectOptions box;
  box.object.shape = grasp::ShapeType::kBox;
  box.object.box_size_m = {0.02, 0.02, 0.02};
  box.center_m = Eigen::Vector3d(0.075, 0.03, -0.023);
  MapperOptions options = Options();
  options.scene.objects = {box};
  options.tip_radius_m = {0.008, 0.008, 0.008, 0.008};
  TeleopMapper tips_only(model_, options);
  options.collision = collision;
  TeleopMapper stopped(model_, options);
  const grasp::Object& placed = stopped.scene().geometry()->objects[0];
  EXPECT_LT(DeepestLink(model_, collision, placed, stopped.last().positions), -0.002);
  Initialize(tips_only);
  frame_ = 0;
  Initialize(stopped);
  const int index = model_.FingerIndex("index");
  MapperOutput a, b;
  for (int i = 0; i < 15; ++i) {  // 5 rad/s at 30 Hz: the index gets there in a few frames
    const HandObservation obs = Observe(Moved(index, {0, 0, -0.03 / stopped.k()[index]}));
    a = tips_only.Update(obs);
    b = stopped.Update(obs);
    EXPECT_LE(DeepestLink(model_, collision, placed, b.positions), 0.001 + 1e-6) << i;
    EXPECT_EQ(b.limit_violations, 0);
  }
  // The tips-only mapper's target projection leaves the tip clear and the proximal link deep.
  EXPECT_EQ(a.fingers[index].squeeze_m, 0.0);
  EXPECT_GT(DeepestLink(model_, collision, placed, a.positions), 0.004);
  // Stopped at contact: touching within the margin, short of the target.
  EXPECT_GT(DeepestLink(model_, collision, placed, b.positions), -0.001);
  EXPECT_GT((b.fingers[index].tip_in_palm - b.fingers[index].target_in_palm).norm(), 0.005);
}

TEST_F(ObjectScene, WithoutObjectsTheLinkStopChangesNothing) {
  MapperOptions options = Options();
  TeleopMapper plain(model_, options);
  options.collision = grasp::HandCollision::FromFile(TELEOP_SOURCE_DIR "/urdf/bh4.urdf", model_);
  TeleopMapper with_collision(model_, options);
  Initialize(plain);
  frame_ = 0;
  Initialize(with_collision);
  for (int i = 0; i < 20; ++i) {
    const HandObservation obs = Observe(Moved(model_.FingerIndex("index"), {0, 0, -0.002 * i}));
    EXPECT_EQ(plain.Update(obs).positions, with_collision.Update(obs).positions);
  }
}

TEST_F(ObjectScene, RefusesBadObjects) {
  SceneOptions options;
  ObjectOptions o;
  o.object.radius_m = -0.01;
  options.objects = {o};
  EXPECT_THROW(Scene(model_, options), std::invalid_argument);
  o.object.radius_m = 0.01;
  o.between = {"pinky"};
  options.objects = {o};
  EXPECT_THROW(Scene(model_, options), std::invalid_argument);
  options.objects.clear();
  options.contact_margin_m = -1;
  EXPECT_THROW(Scene(model_, options), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
