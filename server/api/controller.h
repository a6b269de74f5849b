#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace teleop::server {

/// Outcome of a service call: an HTTP-style status and a JSON body. Errors carry
/// {"error":{"code":"...","message":"..."}} (DESIGN.md §7).
struct ServiceResult {
  int status = 200;
  nlohmann::json body = nlohmann::json::object();

  static ServiceResult Ok(nlohmann::json body = nlohmann::json::object()) {
    return {200, std::move(body)};
  }
  static ServiceResult Error(int status, const std::string& code, const std::string& message) {
    return {status, {{"error", {{"code", code}, {"message", message}}}}};
  }
};

/// What the network side may ask of the running system. Implemented by the pipeline
/// owner; called from network threads, so implementations are thread-safe and never
/// block on the frame loop for long. The network side checks roles before calling.
///
/// Services: the table in server/api/services.h (the same names for REST and WebSocket
/// call_service; there too their args, answers and roles).
class Controller {
 public:
  virtual ~Controller() = default;
  /// Runs service `name` with JSON `args`; unknown names give 404 "unknown_service".
  virtual ServiceResult Call(const std::string& name, const nlohmann::json& args) = 0;
  /// Path of the robot URDF file being driven (served at /api/v1/robot/urdf).
  virtual std::string RobotUrdfPath() const = 0;
};

}  // namespace teleop::server
