#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "tests/support/grasp_scenario.h"
#include "urdf/hand_model.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

using server::testing::Bh4Urdf;

// The error message of applying `patch`, empty if it applied.
std::string ErrorOf(const json& patch) {
  try {
    ApplyConfigJson(DefaultConfig(), patch);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(GraspConfig, ReadsObjectsWithDefaultsAndRoundTrips) {
  const TeleopConfig c =
      ApplyConfigJson(DefaultConfig(), {{"scene",
                                         {{"objects",
                                           {{{"shape", "box"}, {"size_m", {0.03, 0.04, 0.05}}},
                                            {{"shape", "sphere"}, {"center_m", {0.1, 0, -0.03}}}}},
                                          {"contact_margin_m", 0.002}}}});
  ASSERT_EQ(c.scene.objects.size(), 2u);
  EXPECT_EQ(c.scene.objects[0].object.shape, grasp::ShapeType::kBox);
  EXPECT_DOUBLE_EQ(c.scene.objects[0].object.box_size_m.z(), 0.05);
  EXPECT_DOUBLE_EQ(c.scene.objects[0].object.friction, 0.5);
  EXPECT_FALSE(c.scene.objects[0].center_m.has_value());
  EXPECT_DOUBLE_EQ(c.scene.objects[1].center_m->x(), 0.1);
  EXPECT_DOUBLE_EQ(c.scene.contact_margin_m, 0.002);
  const TeleopConfig again = ApplyConfigJson(DefaultConfig(), ConfigToJson(c));
  EXPECT_EQ(ConfigToJson(again), ConfigToJson(c));
  EXPECT_TRUE(DefaultConfig().scene.objects.empty());  // button and pinch have nothing in the way
}

TEST(GraspConfig, RefusesBadObjectsNamingTheKey) {
  auto objects = [](const json& o) { return json{{"scene", {{"objects", json::array({o})}}}}; };
  EXPECT_NE(
      ErrorOf(objects({{"shape", "sphere"}, {"radius_m", -1}})).find("scene.objects[0].radius_m"),
      std::string::npos);
  EXPECT_NE(ErrorOf(objects({{"shape", "torus"}})).find("scene.objects[0].shape"),
            std::string::npos);
  EXPECT_NE(ErrorOf(objects({{"shape", "box"}, {"colour", "red"}})).find("colour"),
            std::string::npos);
  EXPECT_NE(ErrorOf(objects({{"shape", "mesh"}, {"mesh", "/nonexistent.obj"}}))
                .find("scene.objects[0].mesh"),
            std::string::npos);
  EXPECT_NE(ErrorOf(objects({{"shape", "sphere"}, {"friction", -0.5}})).find("friction"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"scene", {{"objects", 3}}}}).find("scene.objects"), std::string::npos);
}

TEST(GraspPipeline, ContactsAndQualityOnlyWhenTheSceneHasObjects) {
  auto plain = Pipeline::Create(Bh4Urdf(), std::nullopt, DefaultConfig());
  const FrameResult none = plain->Tick(0);
  EXPECT_FALSE(none.grasp.active);
  EXPECT_FALSE(FrameSceneMsg(none).contains("contacts"));

  // A sphere resting on the index fingertip ball at home (0.5 mm gap, within the 1 mm margin).
  const urdf::HandModel model =
      urdf::HandModel::FromFile(Bh4Urdf(), urdf::HandModel::DefaultFingers());
  const int index = model.FingerIndex("index");
  const Eigen::Vector3d tip = model.TipInPalm(index, model.FullPositions(model.HomePositions()));
  const Eigen::Vector3d centre = tip - Eigen::Vector3d(0, 0, 0.008 + 0.02 + 0.0005);
  auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, DefaultConfig());
  pipeline->SetConfig({{"scene",
                        {{"objects",
                          {{{"shape", "sphere"},
                            {"radius_m", 0.02},
                            {"center_m", {centre.x(), centre.y(), centre.z()}}}}}}}});
  const FrameResult r = pipeline->Tick(0);
  ASSERT_TRUE(r.grasp.active);
  const json scene = FrameSceneMsg(r);
  ASSERT_EQ(scene["geometry"]["objects"].size(), 1u);
  EXPECT_EQ(scene["geometry"]["objects"][0]["shape"], "sphere");
  bool tip_contact = false;
  for (const json& c : scene["contacts"]) tip_contact |= c["link"] == "index_tip";
  EXPECT_TRUE(tip_contact) << scene["contacts"].dump();
  ASSERT_EQ(scene["quality"].size(), 1u);
  EXPECT_FALSE(scene["quality"][0]["force_closure"]);  // one finger cannot hold a ball
  EXPECT_EQ(scene["quality"][0]["epsilon"], 0.0);
  EXPECT_TRUE(scene["squeeze_m"].contains("index"));
  EXPECT_THROW(pipeline->SetConfig({{"scene", {{"objects", {{{"shape", "cone"}}}}}}}),
               std::invalid_argument);
  EXPECT_EQ(pipeline->GetConfig()["scene"]["objects"].size(), 1u);  // nothing changed
}

}  // namespace
}  // namespace teleop::server::app
