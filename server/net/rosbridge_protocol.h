#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "server/api/controller.h"
#include "server/net/access.h"

namespace teleop::server::net {

/// What a WebSocket session does for the rosbridge protocol (implemented by
/// WebsocketSession; a fake in tests). Every method returns quickly.
class RosbridgePeer {
 public:
  virtual ~RosbridgePeer() = default;
  /// Queues one JSON message to the client.
  virtual void Send(const nlohmann::json& message) = 0;
  /// Topic `topic` (index into Hub::Topics()) goes to the client (`on`) or no longer; while
  /// on, at most one message every `throttle_ns` (0: every one), and up to `queue_length`
  /// (>= 1) of its newest messages wait for the client (older ones are dropped).
  virtual void SetSubscription(size_t topic, bool on, int64_t throttle_ns, size_t queue_length) = 0;
  /// Runs table service `name` (the role already checked) off the socket thread, then
  /// calls `done` with its result, on any thread; the peer lives until `done` has run.
  virtual void CallService(const std::string& name, const nlohmann::json& args,
                           std::function<void(const ServiceResult&)> done) = 0;
  /// Counts one client message refused with an error.
  virtual void CountBadMessage() = 0;
  /// Checks an `auth` op's MAC (Access::AuthenticateRosAuth) and, if it earns a grant, gives
  /// the session that grant's role; returns the check.
  virtual Access::Check Authenticate(const Access::RosAuth& auth) = 0;
};

/// The client side of rosbridge v2 (RobotWebTools/rosbridge_suite ROSBRIDGE_PROTOCOL.md) on
/// /ws, one per session: subscribe (type, throttle_rate, queue_length, id) and unsubscribe,
/// call_service -> service_response {values, result: bool}, the rosapi services, fragment
/// reassembly, set_level, auth (rosauth's MAC of a token: Access::RosAuth); advertise/
/// publish/unadvertise are refused (no topic takes input). A session without a grant
/// (observers need a token and it gave none) may only send auth and set_level.
/// Errors are {"op":"status","level":"error","msg":M,"id"?,"error":{"code","message"}};
/// service_response also carries "status" (HTTP) and, on failure, "error" for the page.
/// Names may come with or without the leading '/'. Not thread-safe: one reader calls it.
class RosbridgeProtocol {
 public:
  /// The longest per-topic queue a subscribe's queue_length gets (larger ones are cut to
  /// it; 0 and 1 both mean the newest message only).
  static constexpr size_t kMaxQueueLength = 100;
  /// Fragments kept at once; the bytes of one reassembled message are capped at `limit`.
  static constexpr size_t kMaxFragmentedMessages = 4;

  /// `grant`: what the client's credentials earned at the upgrade (kNone: none yet).
  /// `robot_description` gives the URDF text (rosapi get_param). `message_limit` caps a
  /// reassembled fragmented message.
  RosbridgeProtocol(Access::Grant grant, std::function<std::string()> robot_description,
                    size_t message_limit);

  /// Handles one complete client message (`was_text`: a text frame), answering through
  /// `peer`.
  void Handle(const std::string& text, bool was_text, RosbridgePeer& peer);
  /// The status error message (the client's level permitting, else null).
  nlohmann::json StatusError(const nlohmann::json& id, const std::string& code,
                             const std::string& message) const;

 private:
  void Dispatch(const nlohmann::json& request, RosbridgePeer& peer, int depth);
  void Subscribe(const nlohmann::json& request, const nlohmann::json& id, RosbridgePeer& peer);
  void Unsubscribe(const nlohmann::json& request, const nlohmann::json& id, RosbridgePeer& peer);
  void Call(const nlohmann::json& request, const nlohmann::json& id, RosbridgePeer& peer);
  void Fragment(const nlohmann::json& request, const nlohmann::json& id, RosbridgePeer& peer,
                int depth);
  void Fail(RosbridgePeer& peer, const nlohmann::json& id, const std::string& code,
            const std::string& message);
  void Apply(size_t topic, RosbridgePeer& peer);
  void Auth(const nlohmann::json& request, const nlohmann::json& id, RosbridgePeer& peer);

  struct Assembly {
    size_t total = 0;
    size_t bytes = 0;
    std::map<size_t, std::string> parts;
  };

  Access::Grant grant_;
  std::function<std::string()> robot_description_;
  const size_t message_limit_;
  int level_ = 3;  // set_level: 0 none, 1 error, 2 warning, 3 info
  /// One subscriber's options.
  struct Subscriber {
    int64_t throttle_ns = 0;
    size_t queue_length = 1;
  };
  // topic index -> subscription id -> its options; a topic is on while it has an id.
  std::map<size_t, std::map<std::string, Subscriber>> subscriptions_;
  std::map<std::string, Assembly> fragments_;
};

/// The reply to call_service `service` (as the client named it) with result `result`:
/// {"op":"service_response","id","service","status":HTTP,"result":ok,"values":V}; V is the
/// body on success (plus "success" and "message" for a std_srvs/Trigger service), else the
/// reason as a string, with "error":{"code","message"} beside it.
nlohmann::json ServiceResponse(const nlohmann::json& id, const std::string& service,
                               const ServiceResult& result, bool trigger);

/// `name` with exactly one leading '/' ("rosapi/topics" -> "/rosapi/topics").
std::string RosName(std::string_view name);

}  // namespace teleop::server::net
