#include "server/app/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace teleop::server::app {
namespace {

using nlohmann::json;

std::string ErrorOf(const json& patch) {
  try {
    ApplyConfigJson(DefaultConfig(), patch);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigDefaults, Bh4TableAndAdultLengths) {
  const TeleopConfig c = DefaultConfig();
  ASSERT_EQ(c.fingers.size(), 4u);
  EXPECT_EQ(c.fingers[0].name, "thumb");
  EXPECT_EQ(c.fingers[0].tip_link, "thumb_tip");
  EXPECT_EQ(c.fingers[0].marker_edges, 3);
  EXPECT_DOUBLE_EQ(c.fingers[0].human_length_m, 0.060);
  EXPECT_EQ(c.fingers[3].marker_edges, 6);
  EXPECT_FALSE(c.fingers[1].k.has_value());
  EXPECT_FALSE(c.palm_from_camera.has_value());
  EXPECT_TRUE(c.robot_from_human.isIdentity());
  EXPECT_EQ(ApplyConfigJson(c, json::object()).fingers.size(), 4u);
}

TEST(ConfigApply, SetsEveryKind) {
  const json patch = json::parse(R"({
    "fingers": {"index": {"k": 1.25, "human_length_m": 0.07}, "thumb": {"tip_link": "t", "marker_edges": 8}},
    "palm": {"camera_from_palm": {"translation_m": [0, 0, 0.5], "rpy": [3.14159265358979, 0, 0]},
             "R_RH": {"rpy": [0, 0, 1.5707963267949]}},
    "init": {"frames": 20, "max_spread_m": 0.002},
    "filter": {"enabled": false, "min_cutoff_hz": 2, "beta": 5, "d_cutoff_hz": 1.5},
    "safety": {"lost_timeout_s": 1.0, "stale_timeout_s": 0.2, "velocity_scale": 0.5},
    "scene": {"button": {"top_center_m": [0.1, 0.02, -0.03], "push_axis": [0, 0, -1], "travel_m": 0.01},
              "pinch": {"fingers": ["thumb", "middle"], "threshold_m": 0.02}}})");
  const TeleopConfig c = ApplyConfigJson(DefaultConfig(), patch);
  EXPECT_DOUBLE_EQ(*c.fingers[1].k, 1.25);
  EXPECT_DOUBLE_EQ(c.fingers[1].human_length_m, 0.07);
  EXPECT_EQ(c.fingers[0].tip_link, "t");
  EXPECT_EQ(c.fingers[0].marker_edges, 8);
  ASSERT_TRUE(c.palm_from_camera.has_value());
  EXPECT_NEAR((*c.palm_from_camera * Eigen::Vector3d(0, 0, 0.5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(c.robot_from_human(1, 0), 1.0, 1e-9);
  EXPECT_EQ(c.init.frames, 20);
  EXPECT_FALSE(c.filter.enabled);
  EXPECT_DOUBLE_EQ(c.filter.beta, 5);
  EXPECT_DOUBLE_EQ(c.safety.velocity_scale, 0.5);
  EXPECT_DOUBLE_EQ(c.scene.button.travel_m, 0.01);
  EXPECT_EQ(c.scene.pinch.finger_b, "middle");
  // Round trip through JSON.
  const TeleopConfig back = ApplyConfigJson(DefaultConfig(), ConfigToJson(c));
  EXPECT_EQ(ConfigToJson(back), ConfigToJson(c));
  // k null resets to the default ratio.
  EXPECT_FALSE(ApplyConfigJson(c, json::parse(R"({"fingers":{"index":{"k":null}}})"))
                   .fingers[1]
                   .k.has_value());
}

TEST(ConfigApply, ErrorsNameTheKey) {
  EXPECT_EQ(ErrorOf(json::parse(R"({"fingers":{"index":{"k":"big"}}})")),
            "config: fingers.index.k must be a number or null");
  EXPECT_EQ(ErrorOf(json::parse(R"({"palm":{"foo":1}})")), "config: unknown key 'palm.foo'");
  EXPECT_EQ(ErrorOf(json::parse(R"({"bogus":1})")), "config: unknown key 'bogus'");
  EXPECT_EQ(ErrorOf(json::parse(R"({"filter":{"beta":true}})")),
            "config: filter.beta must be a number");
  EXPECT_EQ(ErrorOf(json::parse(R"({"init":{"frames":1.5}})")),
            "config: init.frames must be an integer");
  EXPECT_EQ(ErrorOf(json::parse(R"({"safety":{"stale_timeout_s":-1}})")),
            "config: safety.stale_timeout_s must be > 0");
  EXPECT_EQ(ErrorOf(json::parse(R"({"fingers":{"index":{"marker_edges":3}}})")),
            "config: fingers.index.marker_edges is used by two fingers");
  EXPECT_EQ(ErrorOf(json::parse(R"({"fingers":{"little":{"human_length_m":0.05}}})")),
            "config: fingers.little is a new finger: it needs tip_link (and marker_edges, or "
            "follow, or neither to hold)");
  EXPECT_NE(ErrorOf(json::parse(R"({"palm":{"R_RH":[[1,0,0],[0,1,0],[0,0,2]]}})"))
                .find("palm.R_RH must be a rotation"),
            std::string::npos);
  EXPECT_NE(ErrorOf(json::parse(R"({"scene":{"button":{"top_center_m":[1,2]}}})"))
                .find("scene.button.top_center_m"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(json::parse(R"([1,2])")), "config: top level must be an object");
}

// fingers.NAME.tip_offset_m: the fingertip point in the tip link's frame, round trip through
// the report and into the finger specs; a bad one is refused by name and changes nothing.
TEST(ConfigApply, TipOffsetRoundTripsAndReachesTheFingerSpecs) {
  const TeleopConfig config = ApplyConfigJson(
      DefaultConfig(), json::parse(R"({"fingers":{"index":{"tip_offset_m":[0.01,-0.02,0.03]}}})"));
  const json report = ConfigToJson(config);
  EXPECT_EQ(report["fingers"]["index"]["tip_offset_m"], json::parse("[0.01,-0.02,0.03]"));
  EXPECT_EQ(report["fingers"]["thumb"]["tip_offset_m"], json::parse("[0.0,0.0,0.0]"));
  EXPECT_EQ(ApplyConfigJson(DefaultConfig(), report).fingers[1].tip_offset_m,
            config.fingers[1].tip_offset_m);
  bool found = false;
  for (const urdf::FingerSpec& spec : FingerSpecs(config)) {
    if (spec.name != "index") continue;
    found = true;
    EXPECT_EQ(spec.tip_offset, Eigen::Vector3d(0.01, -0.02, 0.03));
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(ErrorOf(json::parse(R"({"fingers":{"index":{"tip_offset_m":[0.01,0.02]}}})")),
            "config: fingers.index.tip_offset_m must be an array of 3 numbers");
  EXPECT_EQ(ErrorOf(json::parse(R"({"fingers":{"index":{"tip_offset_m":[0,"a",0]}}})")),
            "config: fingers.index.tip_offset_m[1] must be a number");
}

TEST(ConfigFile, LoadsAndReportsTheFile) {
  const std::string path = ::testing::TempDir() + "config_test.json";
  { std::ofstream(path) << R"({"fingers":{"ring":{"k":2}}})"; }
  EXPECT_DOUBLE_EQ(*LoadConfigFile(path).fingers[3].k, 2.0);
  { std::ofstream(path) << "{not json"; }
  EXPECT_THROW(LoadConfigFile(path), std::runtime_error);
  { std::ofstream(path) << R"({"filter":{"nope":1}})"; }
  try {
    LoadConfigFile(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'filter.nope'"), std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
  EXPECT_THROW(LoadConfigFile("/nonexistent/config.json"), std::runtime_error);
}

TEST(ConfigFile, AllegroConfigLoadsTheAllegroHand) {
  const TeleopConfig c = LoadConfigFile(std::string(TELEOP_TEST_DATA_DIR) + "/allegro_config.json");
  const urdf::HandModel model = urdf::HandModel::FromFile(
      std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf", FingerSpecs(c));
  EXPECT_EQ(model.fingers().size(), 4u);
  EXPECT_EQ(model.independent_joints().size(), 16u);
  const mapping::MapperOptions o = MapperOptionsFor(c, model);
  EXPECT_NO_THROW(mapping::TeleopMapper(model, o));
}

urdf::HandModel AllegroModel(const TeleopConfig& c) {
  return urdf::HandModel::FromFile(std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf",
                                   FingerSpecs(c));
}

std::string HomeErrorOf(const json& home) {
  const TeleopConfig c =
      ApplyConfigJson(LoadConfigFile(std::string(TELEOP_TEST_DATA_DIR) + "/allegro_config.json"),
                      json{{"robot", {{"home", home}}}});
  try {
    MapperOptionsFor(c, AllegroModel(c));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigRobotHome, SetsTheMapperStartPose) {
  TeleopConfig c = LoadConfigFile(std::string(TELEOP_TEST_DATA_DIR) + "/allegro_config.json");
  c = ApplyConfigJson(c, json::parse(R"({"robot":{"home":{"joint_12.0":0.3,"joint_1.0":0.5}}})"));
  const urdf::HandModel model = AllegroModel(c);
  const mapping::MapperOptions o = MapperOptionsFor(c, model);
  ASSERT_EQ(o.home.size(), 16);
  EXPECT_DOUBLE_EQ(o.home[model.joints()[model.JointIndex("joint_12.0")].independent_index], 0.3);
  EXPECT_DOUBLE_EQ(o.home[model.joints()[model.JointIndex("joint_1.0")].independent_index], 0.5);
  // Every other joint keeps its value in the file's home (or the URDF home).
  c.robot_home.erase("joint_12.0");
  c.robot_home.erase("joint_1.0");
  const Eigen::VectorXd rest = MapperOptionsFor(c, model).home;
  for (Eigen::Index i = 0; i < rest.size(); ++i) {
    const std::string& name = model.joints()[model.independent_joints()[i]].name;
    if (name == "joint_12.0" || name == "joint_1.0") continue;
    EXPECT_DOUBLE_EQ(o.home[i], rest[i]) << name;
  }
  // Round trip; null removes an entry.
  EXPECT_EQ(ApplyConfigJson(DefaultConfig(), ConfigToJson(c)).robot_home, c.robot_home);
  const TeleopConfig cleared =
      ApplyConfigJson(c, json::parse(R"({"robot":{"home":{"joint_12.0":null}}})"));
  EXPECT_EQ(cleared.robot_home.count("joint_12.0"), 0u);
  // The BH4 default has no robot.home: its start pose is the URDF home.
  EXPECT_TRUE(DefaultConfig().robot_home.empty());
}

TEST(ConfigRobotHome, AutoTurnsOnTheAutomaticStartPose) {
  TeleopConfig c = ApplyConfigJson(DefaultConfig(), json::parse(R"({"robot":{"home":"auto"}})"));
  EXPECT_TRUE(c.robot_home_auto);
  const urdf::HandModel model =
      urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", FingerSpecs(c));
  EXPECT_TRUE(MapperOptionsFor(c, model).auto_home);
  EXPECT_EQ(ConfigToJson(c)["robot"]["home"], "auto");
  // GET config's report of the chosen pose (robot.auto_home) reads back without effect.
  json saved = ConfigToJson(c);
  saved["robot"]["auto_home"] = {{"index_abduction", 0.1}};
  const TeleopConfig back = ApplyConfigJson(DefaultConfig(), saved);
  EXPECT_TRUE(back.robot_home_auto);
  EXPECT_TRUE(back.robot_home.empty());
  // A pose object turns it off again.
  const TeleopConfig fixed =
      ApplyConfigJson(c, json::parse(R"({"robot":{"home":{"index_abduction":0.1}}})"));
  EXPECT_FALSE(fixed.robot_home_auto);
  EXPECT_FALSE(MapperOptionsFor(fixed, model).auto_home);
}

// Under "auto" GET config shows the pinch assist and the mapped push axis as in force; the
// same file with robot.home replaced by a pose keeps both (the saved auto home behaves the
// same). Without "auto" they are off unless set; a wrong push_axis word is refused.
TEST(ConfigRobotHome, SavedAutoHomeKeepsThePinchAssistAndTheMappedPushAxis) {
  const TeleopConfig automatic =
      ApplyConfigJson(DefaultConfig(), json::parse(R"({"robot":{"home":"auto"}})"));
  json saved = ConfigToJson(automatic);
  EXPECT_EQ(saved["scene"]["pinch"]["assist"], true);
  EXPECT_EQ(saved["scene"]["button"]["push_axis"], "mapped");
  saved["robot"]["home"] = {{"index_abduction", 0.1}};
  const TeleopConfig kept = ApplyConfigJson(DefaultConfig(), saved);
  const urdf::HandModel model = urdf::HandModel::FromFile(
      std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", FingerSpecs(kept));
  const mapping::MapperOptions o = MapperOptionsFor(kept, model);
  EXPECT_FALSE(o.auto_home);
  EXPECT_TRUE(o.pinch_assist);
  EXPECT_TRUE(o.mapped_push_axis);
  EXPECT_FALSE(o.scene.button.push_axis.has_value());
  const mapping::MapperOptions plain = MapperOptionsFor(DefaultConfig(), model);
  EXPECT_FALSE(plain.pinch_assist || plain.mapped_push_axis);
  EXPECT_TRUE(ConfigToJson(DefaultConfig())["scene"]["button"]["push_axis"].is_null());
  EXPECT_EQ(ErrorOf(json::parse(R"({"scene":{"button":{"push_axis":"down"}}})")),
            "config: scene.button.push_axis must be [x, y, z], \"mapped\" or null");
  EXPECT_EQ(ErrorOf(json::parse(R"({"scene":{"pinch":{"assist":1}}})")),
            "config: scene.pinch.assist must be true or false");
}

TEST(ConfigSafety, WorkspaceTolerance) {
  EXPECT_EQ(ErrorOf(json::parse(R"({"safety":{"workspace_tolerance_m":-0.001}})")),
            "config: safety.workspace_tolerance_m must be >= 0");
  EXPECT_EQ(ErrorOf(json::parse(R"({"safety":{"workspace_tolerance_m":"2mm"}})")),
            "config: safety.workspace_tolerance_m must be a number");
  const TeleopConfig c =
      ApplyConfigJson(DefaultConfig(), json::parse(R"({"safety":{"workspace_tolerance_m":0}})"));
  EXPECT_EQ(c.safety.workspace_tolerance_m, 0.0);
}

TEST(ConfigRobotHome, ErrorsNameTheKey) {
  EXPECT_EQ(ErrorOf(json::parse(R"({"robot":{"home":{"joint_1.0":"bent"}}})")),
            "config: robot.home.joint_1.0 must be a number");
  EXPECT_EQ(ErrorOf(json::parse(R"({"robot":{"home":[0.1]}})")),
            "config: robot.home must be \"auto\" or an object: joint name -> position (rad)");
  EXPECT_EQ(ErrorOf(json::parse(R"({"robot":{"home":"automatic"}})")),
            "config: robot.home must be \"auto\" or an object: joint name -> position (rad)");
  EXPECT_EQ(ErrorOf(json::parse(R"({"robot":{"pose":{}}})")), "config: unknown key 'robot.pose'");
  EXPECT_EQ(HomeErrorOf(json::parse(R"({"joint_99":0.1})")),
            "config: robot.home.joint_99 names no joint of the hand model 'allegro_right'");
  EXPECT_EQ(HomeErrorOf(json::parse(R"({"joint_12.0":0.1})")),
            "config: robot.home.joint_12.0 = 0.1 is outside the joint limits [0.263, 1.396]");
  EXPECT_EQ(HomeErrorOf(json::parse(R"({"joint_3.0_tip":0.0})")),
            "config: robot.home.joint_3.0_tip is not an independent joint (fixed or mimic)");
  EXPECT_EQ(HomeErrorOf(json::parse(R"({"joint_1.0":0.5})")), "");
}

}  // namespace
}  // namespace teleop::server::app

namespace teleop::server::app {
namespace {

TEST(ConfigHandTable, LockedJointsFollowAndRemovedFingers) {
  TeleopConfig c = ApplyConfigJson(
      DefaultConfig(),
      json::parse(R"({"fingers":{"ring":null,"little":{"tip_link":"ring_tip","follow":"middle"}},
                      "robot":{"locked_joints":["index_abduction"]}})"));
  ASSERT_EQ(c.fingers.size(), 4u);  // ring removed, little added
  EXPECT_EQ(c.fingers.back().follow, "middle");
  EXPECT_EQ(FingerMarkers(c).size(), 3u);  // little has no marker of its own
  const urdf::HandModel model =
      urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", FingerSpecs(c));
  const mapping::MapperOptions o = MapperOptionsFor(c, model);
  EXPECT_EQ(o.fingers[3].follow, model.FingerIndex("middle"));
  EXPECT_FALSE(o.fingers[3].marker);
  ASSERT_EQ(o.ik.locked_variables.size(), 1u);
  EXPECT_EQ(o.ik.locked_variables[0],
            model.joints()[model.JointIndex("index_abduction")].independent_index);
  const json round = ConfigToJson(c);
  EXPECT_EQ(round["robot"]["locked_joints"], json::array({"index_abduction"}));
  EXPECT_EQ(round["fingers"]["little"]["follow"], "middle");
  EXPECT_TRUE(round["fingers"]["little"]["marker_edges"].is_null());
  c = ApplyConfigJson(c, json::parse(R"({"robot":{"locked_joints":["nope"]}})"));
  try {
    MapperOptionsFor(c, model);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot.locked_joints[0]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace teleop::server::app
