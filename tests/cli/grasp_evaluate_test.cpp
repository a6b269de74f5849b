// `bh4-teleop grasp evaluate`: a saved grasp's quality without a server. The fixture
// tests/data/grasp/bh4_ball_grasp.json was saved by `serve` (POST /api/v1/grasps) while the
// grasp scenario held the ball of bh4_grasp_config.json; its "quality" is what the server
// computed live.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

using nlohmann::json;

struct EvaluateRun {
  int exit_code = -1;
  std::string out, err;
};

EvaluateRun Evaluate(const std::string& name, const std::string& extra) {
  const std::string base = ::testing::TempDir() + "grasp_evaluate_" + name;
  const std::string cmd = std::string(TELEOP_BINARY) + " grasp evaluate " + extra + " > " + base +
                          ".out 2> " + base + ".err";
  EvaluateRun run;
  run.exit_code = std::system(cmd.c_str());
  std::ifstream out(base + ".out"), err(base + ".err");
  run.out.assign(std::istreambuf_iterator<char>(out), {});
  run.err.assign(std::istreambuf_iterator<char>(err), {});
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return run;
}

const std::string kData = TELEOP_TEST_DATA_DIR;
const std::string kGrasp = kData + "/grasp/bh4_ball_grasp.json";

json Saved() {
  std::ifstream in(kGrasp);
  return json::parse(in);
}

TEST(GraspEvaluate, ASavedGraspEvaluatesToTheQualityTheServerSaved) {
  const EvaluateRun run = Evaluate("json", "--grasp " + kGrasp + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(run.out);
  const json saved = Saved()["quality"];
  ASSERT_TRUE(saved["force_closure"].get<bool>());
  EXPECT_TRUE(result["force_closure"].get<bool>());
  EXPECT_DOUBLE_EQ(result["epsilon"].get<double>(), saved["epsilon"].get<double>());
  EXPECT_DOUBLE_EQ(result["volume"].get<double>(), saved["volume"].get<double>());
  EXPECT_EQ(result["contacts"], saved["contacts"]);
  EXPECT_EQ(result["object_from"], "grasp");

  const EvaluateRun text = Evaluate("text", "--grasp " + kGrasp);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("force_closure: true"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("object: ball saved with the grasp"), std::string::npos) << text.out;
}

TEST(GraspEvaluate, TheConfigsObjectReplacesTheSavedOne) {
  // The same ball, 5 mm larger, where bh4_grasp_config.json places it: the fingers press
  // into it, so the contacts and the epsilon differ from the saved ones.
  json config;
  std::ifstream(kData + "/bh4_grasp_config.json") >> config;
  config["scene"]["objects"][0]["radius_m"] = 0.03;
  const std::string path = ::testing::TempDir() + "grasp_evaluate_bigger.json";
  std::ofstream(path) << config.dump();
  const EvaluateRun run = Evaluate("bigger", "--grasp " + kGrasp + " --config " + path + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(run.out);
  EXPECT_EQ(result["object_from"], "config");
  EXPECT_NE(result["epsilon"].get<double>(), Saved()["quality"]["epsilon"].get<double>());
  std::remove(path.c_str());
}

TEST(GraspEvaluate, BadInputIsOneClearLine) {
  EvaluateRun run = Evaluate("missing", "--grasp /nonexistent/grasp.json");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("cannot read grasp file /nonexistent/grasp.json"), std::string::npos)
      << run.err;
  run = Evaluate("nograsp", "");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("--grasp"), std::string::npos) << run.err;
  // The Allegro has none of the BH4's joints.
  run = Evaluate("allegro", "--grasp " + kGrasp + " --hand " + kData +
                                "/allegro_hand_right.urdf --config " + kData +
                                "/allegro_config.json");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("no position for the hand's joint"), std::string::npos) << run.err;
  const std::string junk = ::testing::TempDir() + "grasp_evaluate_junk.json";
  std::ofstream(junk) << "{\"format\":\"bh4-teleop.grasp\",\"version\":7}";
  run = Evaluate("junk", "--grasp " + junk);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("unknown version"), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  std::remove(junk.c_str());
  run = Evaluate("usage", "--grasp " + kGrasp + " --bogus 1");
  EXPECT_NE(run.exit_code, 0);
}

}  // namespace
