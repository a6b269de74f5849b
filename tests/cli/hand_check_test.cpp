#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace {

struct CheckRun {
  int exit_code = -1;
  std::string out;
};

/// Runs `bh4-teleop hand check` with `extra` arguments; stdout and stderr together.
CheckRun HandCheck(const std::string& name, const std::string& extra) {
  const std::string file = ::testing::TempDir() + "hand_check_" + name + ".txt";
  const std::string cmd =
      std::string(TELEOP_BINARY) + " hand check " + extra + " > " + file + " 2>&1";
  CheckRun run;
  run.exit_code = std::system(cmd.c_str());
  std::ifstream in(file);
  run.out.assign(std::istreambuf_iterator<char>(in), {});
  std::remove(file.c_str());
  return run;
}

std::string WriteConfig(const std::string& name, const std::string& json) {
  const std::string path = ::testing::TempDir() + "hand_check_" + name + ".json";
  std::ofstream(path) << json;
  return path;
}

const std::string kData = TELEOP_TEST_DATA_DIR;
const std::string kBh4 = std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf";

TEST(HandCheck, WrongTipLinkNamesTheConfigurationAndSuggestsATable) {
  const CheckRun run = HandCheck("tips", "--hand " + kData + "/wrist_hand.urdf");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("fingers.ring.tip_link"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("the finger table is wrong, not the URDF"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("invalid URDF"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("suggested finger table"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\"tip_link\": \"middle_tip\""), std::string::npos) << run.out;
}

TEST(HandCheck, ListsFingersMimicRulesAndThePalmFrame) {
  const CheckRun run = HandCheck("bh4", "--hand " + kBh4);
  EXPECT_NE(run.out.find("root link 'palm'"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("finger index: tip link 'index_tip'"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("index_distal = 0.8 x index_middle"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("pinch thumb-index"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("problem: palm.R_RH"), std::string::npos) << run.out;
}

TEST(HandCheck, WrongPalmRotationIsAProblemNamingRRH) {
  const std::string config = WriteConfig("rrh", R"({"palm": {"R_RH": {"rpy": [0, -1.5708, 0]}}})");
  const CheckRun run = HandCheck("rrh", "--hand " + kBh4 + " --config " + config);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("problem: palm.R_RH"), std::string::npos) << run.out;
  std::remove(config.c_str());
}

// The README's Allegro configuration starts the fingers bent (its robot.home): the R_RH check
// reads the open hand's direction (+z), so it is not called 48 deg off; and its fingertips,
// which lie on the abduction axes of the straight fingers (a singular pose, not a phalanx),
// are not taken for missing tip points.
TEST(HandCheck, AllegroAsTheReadmeConfiguresItHasNoProblems) {
  for (const std::string config : {"allegro_config.json", "allegro_auto_config.json"}) {
    const CheckRun run = HandCheck(
        "allegro", "--hand " + kData + "/allegro_hand_right.urdf --config " + kData + "/" + config);
    EXPECT_EQ(run.exit_code, 0) << config << "\n" << run.out;
    EXPECT_NE(run.out.find("fingers point along [0.00, 0.00, 1.00]"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("with 0 deg error"), std::string::npos) << run.out;
    EXPECT_EQ(run.out.find("tip_offset_m"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("hand check: no problems"), std::string::npos) << run.out;
  }
}

TEST(HandCheck, HomeThatPushesAMimicFollowerOutIsRefusedNamingIt) {
  // index_j2 = 1.5 index_j1 leaves its [0, 1.2] limits at index_j1 = 1.0 (inside [0, 1.5]).
  const std::string config = WriteConfig(
      "home",
      R"({"fingers": {"middle": null, "ring": null}, "robot": {"home": {"index_j1": 1.0}}})");
  const CheckRun run = HandCheck("home", "--hand " + kData + "/mimic_hand.urdf --config " + config);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("robot.home"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("mimic joint 'index_j2'"), std::string::npos) << run.out;
  std::remove(config.c_str());
}

// The Inspire with robot.home "auto" only: R_RH is 90 deg off, which the check names (with
// the rotation to use) and blames for what the rehearsal does not do.
TEST(HandCheck, InspireWithAutoHomeOnlyNamesRRH) {
  const std::string config = WriteConfig("inspire_auto", R"({"robot": {"home": "auto"}})");
  const CheckRun run =
      HandCheck("inspire_auto", "--hand " + kData + "/inspire_hand/inspire_hand_right.urdf" +
                                    " --config " + config);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("problem: palm.R_RH"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("{\"rpy\": [-1.4223, -1.5401, 1.4223]}"), std::string::npos) << run.out;
  std::remove(config.c_str());
}

// Configured as the check says, the rehearsal (the synthetic pinch and press through the
// mapper, from the pose "auto" chooses) closes the pinch and presses the button.
TEST(HandCheck, InspireAsSuggestedHasNoProblems) {
  const CheckRun run =
      HandCheck("inspire", "--hand " + kData + "/inspire_hand/inspire_hand_right.urdf --config " +
                               kData + "/inspire_hand/inspire_config.json");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("robot.home \"auto\" chose {"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("(synthetic:pinch): closest"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(": closes; joint limit violations: 0"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("(synthetic:button-press): pressed by index"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("hand check: no problems"), std::string::npos) << run.out;
}

// A push axis the index cannot push along (sideways): the rehearsal's press fails and the
// check names the key, though the URDF home alone says nothing about it.
TEST(HandCheck, ButtonTheRehearsalCannotPressIsAProblem) {
  const std::string config =
      WriteConfig("inspire_axis", R"({"palm": {"R_RH": {"rpy": [-1.4223, -1.5401, 1.4223]}},
                          "robot": {"home": "auto"}, "scene": {"button": {"push_axis": [0, 1, 0]}}})");
  const CheckRun run =
      HandCheck("inspire_axis", "--hand " + kData + "/inspire_hand/inspire_hand_right.urdf" +
                                    " --config " + config);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("NOT pressed by index"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("problem: scene.button.push_axis"), std::string::npos) << run.out;
  std::remove(config.c_str());
}

TEST(HandCheck, ShadowFixtureWithAutoHome) {
  const CheckRun run =
      HandCheck("shadow", "--hand " + kData + "/shadow_hand/shadow_hand_right.urdf --config " +
                              kData + "/shadow_hand/shadow_config.json");
  EXPECT_NE(run.out.find("finger index: tip link 'fftip'"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("shared WRJ2, WRJ1"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("robot.home \"auto\" chose {"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("pinch thumb-index"), std::string::npos) << run.out;
}

}  // namespace

// A three-finger hand (the Barrett hand's shape): the suggested table removes the default
// finger it has no leaf for, so a user who saves it as printed gets past the finger table.
TEST(HandCheck, TheSuggestedTableOfAThreeFingerHandWorksAsPrinted) {
  std::string urdf = "<robot name=\"three\"><link name=\"base\"/>";
  for (int f = 1; f <= 3; ++f) {
    const std::string n = std::to_string(f), y = std::to_string(0.03 * (f - 2));
    urdf +=
        "<link name=\"f" + n + "_prox\"/><link name=\"f" + n + "_dist\"/>" + "<joint name=\"f" + n +
        "_j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"f" + n +
        "_prox\"/><origin xyz=\"0.05 " + y +
        " 0\"/><axis xyz=\"0 1 0\"/><limit lower=\"0\" upper=\"1.5\" effort=\"1\" "
        "velocity=\"2\"/>" +
        "</joint><joint name=\"f" + n + "_j2\" type=\"revolute\"><parent link=\"f" + n +
        "_prox\"/><child link=\"f" + n +
        "_dist\"/><origin xyz=\"0.05 0 0\"/><axis xyz=\"0 1 0\"/><limit lower=\"0\" upper=\"1.5\" "
        "effort=\"1\" velocity=\"2\"/></joint>";
  }
  urdf += "</robot>";
  const std::string hand = ::testing::TempDir() + "hand_check_three.urdf";
  std::ofstream(hand) << urdf;
  const CheckRun first = HandCheck("three", "--hand " + hand);
  EXPECT_NE(first.exit_code, 0);
  const size_t at = first.out.find("{\"fingers\"");
  ASSERT_NE(at, std::string::npos) << first.out;
  const std::string table = first.out.substr(at, first.out.find("}}", at) + 2 - at);
  EXPECT_NE(table.find("\"ring\": null"), std::string::npos) << table;
  const CheckRun second =
      HandCheck("three_table", "--hand " + hand + " --config " + WriteConfig("three", table));
  EXPECT_EQ(second.out.find("is not a link of the URDF"), std::string::npos) << second.out;
  EXPECT_NE(second.out.find("finger middle: tip link 'f3_dist'"), std::string::npos) << second.out;
  // Its last links are phalanges whose origin is the last joint: that joint cannot move the
  // tip until the fingertip point is given.
  EXPECT_NE(second.out.find("problem: fingers.index.tip_offset_m: joint 'f2_j2' does not move"),
            std::string::npos)
      << second.out;
  const std::string with_tips =
      "{\"fingers\": {\"thumb\": {\"tip_link\": \"f1_dist\", \"tip_offset_m\": [0.04, 0, 0]}, "
      "\"index\": {\"tip_link\": \"f2_dist\", \"tip_offset_m\": [0.04, 0, 0]}, "
      "\"middle\": {\"tip_link\": \"f3_dist\", \"tip_offset_m\": [0.04, 0, 0]}, "
      "\"ring\": null}}";
  const CheckRun third = HandCheck(
      "three_tips", "--hand " + hand + " --config " + WriteConfig("three_tips", with_tips));
  EXPECT_EQ(third.out.find("tip_offset_m"), std::string::npos) << third.out;
  EXPECT_NE(third.out.find("tip link 'f2_dist' + [40.0, 0.0, 0.0] mm"), std::string::npos)
      << third.out;
}
