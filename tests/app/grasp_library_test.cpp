#include "server/app/grasp_library.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "tests/support/grasp_scenario.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

using server::testing::Bh4GraspConfig;
using server::testing::Bh4Urdf;
using server::testing::GraspScenarioTips;
using server::testing::SyntheticStampNs;

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("bh4_grasp_library_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The grasp scenario's true fingertips fed straight into the mapping (no images): the hand
// closes thumb, index and middle around the ball of bh4_grasp_config.json.
FrameResult PlayGraspScenario(Pipeline& pipeline) {
  pipeline.StartInitialization();
  FrameResult last;
  const int64_t frames = 90;  // still until 45, closed by 75, then held
  for (int64_t i = 0; i < frames; ++i)
    last = pipeline.ProcessObservations(i, SyntheticStampNs(i), GraspScenarioTips(i));
  return last;
}

GraspSnapshot SnapshotOf(const Pipeline& pipeline, const FrameResult& r, const std::string& name) {
  GraspSnapshot s;
  s.name = name;
  s.model = &pipeline.model();
  s.urdf_text = ReadText(Bh4Urdf());
  s.positions = r.mapping.positions;
  s.geometry = r.mapping.scene.geometry;
  s.state = r.grasp;
  s.k = {{"index", 1.0}};
  s.stamp_ns = 1'800'000'000'123'000'000;
  return s;
}

TEST(GraspLibrary, ASavedGraspReloadsAndReEvaluatesToTheSameEpsilon) {
  auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, LoadConfigFile(Bh4GraspConfig()));
  const FrameResult held = PlayGraspScenario(*pipeline);
  ASSERT_TRUE(held.grasp.active);
  ASSERT_TRUE(held.grasp.quality[0].force_closure);
  ASSERT_GT(held.grasp.quality[0].epsilon, 0.0);

  GraspLibrary library(TempDir("reload"));
  const json saved = library.Save(MakeGraspRecord(SnapshotOf(*pipeline, held, "Ball, 3 fingers")));
  EXPECT_EQ(saved["id"], "ball-3-fingers");
  const json record = LoadGraspRecord(library.dir() / "ball-3-fingers.json");
  EXPECT_EQ(record["quality"]["epsilon"].get<double>(), held.grasp.quality[0].epsilon);
  EXPECT_EQ(record["hand"]["name"], pipeline->model().name());
  EXPECT_EQ(record["hand"]["urdf_fnv1a64"].get<std::string>().size(), 16u);
  EXPECT_EQ(record["stamp"], "2027-01-15T08:00:00.123Z");
  // Mimic joints are stored with the rule applied (the BH4 has four).
  ASSERT_EQ(record["mimic_joint_state"]["name"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const std::string name = record["mimic_joint_state"]["name"][i];
    bool found = false;
    for (size_t m = 0; m < held.mimic_joint_names.size(); ++m) {
      if (held.mimic_joint_names[m] != name) continue;
      EXPECT_DOUBLE_EQ(record["mimic_joint_state"]["position"][i].get<double>(),
                       held.mimic_positions[static_cast<Eigen::Index>(m)]);
      found = true;
    }
    EXPECT_TRUE(found) << name;
  }
  for (const char* finger : {"thumb", "index", "middle", "ring"})
    EXPECT_TRUE(record["fingertips_m"].contains(finger)) << finger;
  EXPECT_GE(record["contacts"].size(), 3u);

  // A hand loaded afresh from the files alone gives the same contacts and the same epsilon.
  const urdf::HandModel model =
      urdf::HandModel::FromFile(Bh4Urdf(), FingerSpecs(LoadConfigFile(Bh4GraspConfig())));
  const auto collision = grasp::HandCollision::FromFile(Bh4Urdf(), model);
  const GraspEvaluation again = EvaluateGraspRecord(record, model, collision);
  EXPECT_TRUE(again.quality.force_closure);
  EXPECT_DOUBLE_EQ(again.quality.epsilon, held.grasp.quality[0].epsilon);
  EXPECT_DOUBLE_EQ(again.quality.volume, held.grasp.quality[0].volume);
  EXPECT_EQ(again.contacts, held.grasp.contacts_per_object[0]);

  // The same grasp on a ball twice as large (not touched the same way) is another grasp.
  grasp::Object bigger = ObjectFromJson(record["object"]);
  bigger.radius_m *= 2;
  EXPECT_NE(EvaluateGraspRecord(record, model, collision, &bigger).quality.epsilon,
            again.quality.epsilon);
  std::filesystem::remove_all(library.dir());
}

TEST(GraspLibrary, SavesListsGetsAndRemovesByIdNewestFirst) {
  auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, LoadConfigFile(Bh4GraspConfig()));
  const FrameResult open = pipeline->Tick(0);  // the home pose: the ball untouched
  GraspLibrary library(TempDir("crud"));
  EXPECT_TRUE(library.List().empty());  // no folder yet: nothing, no error
  GraspSnapshot first = SnapshotOf(*pipeline, open, "Pre-shape");
  const json a = library.Save(MakeGraspRecord(first));
  first.stamp_ns += 1000000000;
  const json b = library.Save(MakeGraspRecord(first));
  first.name = "日本";  // no ASCII letter: the id falls back to "grasp"
  first.stamp_ns += 1000000000;
  const json c = library.Save(MakeGraspRecord(first));
  EXPECT_EQ(a["id"], "pre-shape");
  EXPECT_EQ(b["id"], "pre-shape-2");
  EXPECT_EQ(c["id"], "grasp");
  EXPECT_FALSE(a["quality"]["force_closure"].get<bool>());
  EXPECT_EQ(a["quality"]["contacts"], 0);
  const auto list = library.List();
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[0]["id"], "grasp");
  EXPECT_EQ(list[2]["id"], "pre-shape");
  EXPECT_EQ(list[0]["object"]["shape"], "sphere");
  EXPECT_EQ(library.Get("pre-shape-2")->value("stamp_ns", int64_t{0}), first.stamp_ns - 1000000000);
  EXPECT_FALSE(library.Get("nothing-here").has_value());
  EXPECT_TRUE(library.Remove("pre-shape"));
  EXPECT_FALSE(library.Remove("pre-shape"));
  EXPECT_EQ(library.List().size(), 2u);
  // A file that is not a grasp is not listed, and reading it is a clear error.
  std::ofstream(library.dir() / "junk.json") << "{\"format\":\"something else\"}";
  EXPECT_EQ(library.List().size(), 2u);
  EXPECT_THROW(library.Get("junk"), std::runtime_error);
  std::filesystem::remove_all(library.dir());
}

TEST(GraspLibrary, RefusesBadIdsNamesAndRecords) {
  GraspLibrary library(TempDir("bad"));
  for (const std::string& id : std::vector<std::string>{"", "../etc/passwd", "A", "-x", "a/b",
                                                        "a.json", std::string(81, 'a')}) {
    EXPECT_FALSE(IsGraspId(id)) << id;
    EXPECT_THROW(library.Get(id), std::invalid_argument) << id;
    EXPECT_THROW(library.Remove(id), std::invalid_argument) << id;
  }
  EXPECT_TRUE(IsGraspId("ball-3-fingers"));
  for (const std::string& name :
       std::vector<std::string>{"", "   ", "tab\there", std::string(81, 'n')})
    EXPECT_THROW(CheckGraspName(name), std::invalid_argument) << name;
  EXPECT_NO_THROW(CheckGraspName("Ball, 3 fingers"));

  GraspSnapshot empty;
  EXPECT_THROW(MakeGraspRecord(empty), std::invalid_argument);  // no hand
  const urdf::HandModel model =
      urdf::HandModel::FromFile(Bh4Urdf(), urdf::HandModel::DefaultFingers());
  empty.model = &model;
  empty.geometry = std::make_shared<mapping::SceneGeometry>();
  EXPECT_THROW(MakeGraspRecord(empty), std::invalid_argument);  // no object

  const auto collision = grasp::HandCollision::FromFile(Bh4Urdf(), model);
  json record = {{"joint_state", {{"name", {"index_joint_0"}}, {"position", {0.1}}}}};
  try {
    EvaluateGraspRecord(record, model, collision);
    ADD_FAILURE() << "a record lacking joints was evaluated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no position for the hand's joint"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ObjectFromJson({{"shape", "torus"}}), std::invalid_argument);
  EXPECT_THROW(
      ObjectFromJson({{"shape", "sphere"},
                      {"radius_m", -1},
                      {"pose", {{"position_m", {0, 0, 0}}, {"quaternion_xyzw", {0, 0, 0, 1}}}}}),
      std::invalid_argument);
  EXPECT_THROW(ObjectFromJson({{"shape", "sphere"}}), std::invalid_argument);  // no pose
  const auto bad = library.dir().parent_path() / "bh4_not_a_grasp.json";
  std::ofstream(bad) << "not json";
  EXPECT_THROW(LoadGraspRecord(bad), std::runtime_error);
  std::filesystem::remove(bad);
  EXPECT_THROW(LoadGraspRecord("/nonexistent/grasp.json"), std::runtime_error);
}

}  // namespace
}  // namespace teleop::server::app
