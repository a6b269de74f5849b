#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "server/api/controller.h"
#include "server/net/http_context.h"
#include "server/net/hub.h"
#include "server/app/teleop_system.h"

namespace teleop::fuzz {

/// The operator token of the in-process server.
inline constexpr const char* kToken = "fuzz-token";

/// A scratch folder of this process (under $TMPDIR) where everything a target writes or
/// reads from a fuzzed path goes. Created on first use. The working directory is left
/// alone: libFuzzer reads the corpus and writes crash inputs relative to it.
const std::filesystem::path& ScratchDir();

/// Writes `bytes` to `name` under ScratchDir() and returns the path.
std::string WriteScratchFile(const std::string& name, std::string_view bytes);

/// A Controller in front of a real, running TeleopSystem that keeps fuzzed arguments off
/// the real filesystem: record.start and calibration.save get a fixed path in the scratch
/// folder (same type checks: a non-string still goes through unchanged), source.put only
/// reaches the system for "images:" specs of a relative path without "..", resolved in the
/// scratch folder (others are
/// answered here with 400 "fuzz_not_forwarded": synthetic/camera/video sources would
/// render, open devices or read arbitrary files). After a call that may have changed the
/// system, Reset() puts config, mapping, estop, clutch and source back.
class GuardedController : public server::Controller {
 public:
  explicit GuardedController(server::app::TeleopSystem& system);
  server::ServiceResult Call(const std::string& name, const nlohmann::json& args) override;
  std::string RobotUrdfPath() const override { return system_.RobotUrdfPath(); }
  /// Restores the state saved at start if a mutating call went through since the last reset.
  void Reset();

 private:
  server::app::TeleopSystem& system_;
  nlohmann::json initial_config_;
  std::string initial_source_;
  bool dirty_ = false;
};

/// The process-wide in-process server: a Hub, a started TeleopSystem on a quiet
/// images: source (one 160x120 pair, the next frame due after 1000 s, so the pipeline
/// thread stays idle), the GuardedController and a ServerContext (token kToken, web dir
/// the source tree's web/, one worker thread). No sockets.
struct FuzzServer {
  FuzzServer();
  ~FuzzServer();
  std::shared_ptr<server::net::Hub> hub;
  std::unique_ptr<server::app::TeleopSystem> system;
  std::unique_ptr<GuardedController> controller;
  std::shared_ptr<server::net::ServerContext> context;
  /// Waits until every job posted to context->workers so far has run.
  void DrainWorkers();
};

/// The shared FuzzServer, built on first use and never destroyed (libFuzzer exits).
FuzzServer& Server();

/// Splits `data` into parts at every occurrence of `separator` (for multi-message inputs).
std::vector<std::string> SplitInput(const uint8_t* data, size_t size, std::string_view separator);

}  // namespace teleop::fuzz
