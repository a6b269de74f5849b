// Regression tests for inputs found by the libFuzzer targets of tests/fuzz (issue 7):
// each feeds a crashing input through the same function and expects a clear error.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "server/app/config.h"

namespace teleop::server::app {
namespace {

// config_fuzz: a number too large for a double ("1e999") made nlohmann::json throw
// out_of_range (406), which LoadConfigFile did not turn into its documented
// std::runtime_error naming the file: `serve --config` terminated.
TEST(ConfigFuzzRegression, NumberOverflowIsRefusedNamingTheFile) {
  const std::string path = TELEOP_TEST_DATA_DIR "/fuzz/config_number_overflow.json";
  try {
    LoadConfigFile(path);
    FAIL() << "a config with 1e999 loaded";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("not valid JSON"), std::string::npos) << message;
  }
}

// config_fuzz: a button push axis of [9, 0, -1] is kept normalized; saving and loading that
// unit axis normalized it again, which moved its last bits, so the saved config did not
// load back to itself. A saved axis now loads as it is.
TEST(ConfigFuzzRegression, ASavedPushAxisLoadsBitForBit) {
  const TeleopConfig config =
      LoadConfigFile(TELEOP_TEST_DATA_DIR "/fuzz/config_push_axis_renormalized.json");
  ASSERT_TRUE(config.scene.button.push_axis);
  EXPECT_NEAR(config.scene.button.push_axis->norm(), 1.0, 1e-15);
  const nlohmann::json saved = ConfigToJson(config);
  EXPECT_EQ(ConfigToJson(ApplyConfigJson(DefaultConfig(), saved)), saved);
}

}  // namespace
}  // namespace teleop::server::app
