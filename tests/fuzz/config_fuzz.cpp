// Fuzzes the config loader (server/config.cpp): the input is a --config file, read by
// LoadConfigFile. A config that loads must round-trip (ConfigToJson then ApplyConfigJson
// over the defaults gives the same JSON), and, when its finger table is the BH4 one,
// give mapper options that TeleopMapper either accepts or refuses with invalid_argument.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "mapping/teleop_mapper.h"
#include "server/app/config.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  fprintf(stderr, "config: %s\n", what.c_str());
  abort();
}

const teleop::urdf::HandModel& Bh4() {
  static const auto* model = new teleop::urdf::HandModel(teleop::urdf::HandModel::FromFile(
      TELEOP_SOURCE_DIR "/urdf/bh4.urdf", teleop::server::app::FingerSpecs(teleop::server::app::DefaultConfig())));
  return *model;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = teleop::fuzz::WriteScratchFile(
      "config.json", std::string_view(reinterpret_cast<const char*>(data), size));
  teleop::server::app::TeleopConfig config;
  try {
    config = teleop::server::app::LoadConfigFile(path);
  } catch (const std::runtime_error&) {
    return 0;  // refused with a message: fine
  }
  const nlohmann::json saved = teleop::server::app::ConfigToJson(config);
  try {
    const auto again = teleop::server::app::ApplyConfigJson(teleop::server::app::DefaultConfig(), saved);
    if (teleop::server::app::ConfigToJson(again) != saved)
      Fail("round trip changed the config: " + saved.dump());
  } catch (const std::exception& e) {
    Fail(std::string("a loaded config does not load again from its own JSON: ") + e.what() + "\n" +
         saved.dump());
  }
  const auto markers = teleop::server::app::FingerMarkers(config);
  const auto specs = teleop::server::app::FingerSpecs(config);
  if (markers.size() != config.fingers.size() || specs.size() != config.fingers.size())
    Fail("finger tables differ");
  const auto default_specs = teleop::server::app::FingerSpecs(teleop::server::app::DefaultConfig());
  bool same_table = specs.size() == default_specs.size();
  for (size_t i = 0; same_table && i < specs.size(); ++i) {
    same_table =
        specs[i].name == default_specs[i].name && specs[i].tip_link == default_specs[i].tip_link;
  }
  if (!same_table) return 0;
  try {
    teleop::mapping::TeleopMapper mapper(Bh4(), teleop::server::app::MapperOptionsFor(config, Bh4()));
  } catch (const std::invalid_argument&) {
    // refused with a message: fine
  }
  return 0;
}
