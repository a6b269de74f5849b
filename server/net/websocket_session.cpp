#include "server/net/websocket_session.h"

#include <atomic>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl/error.hpp>
#include <chrono>
#include <iostream>

#include "common/steady_clock.h"
#include "server/api/services.h"
#include "server/net/rest_routes.h"
#include "server/net/rosapi.h"
#include "server/net/service_calls.h"
#include "server/net/static_files.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

std::atomic<uint64_t> next_session_id{1};
constexpr size_t kFragmentedLimitFactor = 16;    // a fragmented message: 16 x the frame limit
constexpr uintmax_t kMaxAssetBytes = 64u << 20;  // a Foxglove asset (a mesh) at most 64 MiB

/// A Foxglove fetchAsset: the robot file that `uri` names (ResolveRobotAsset), read whole.
AssetReply RobotAsset(const ServerContext& context, const std::string& uri) {
  const std::filesystem::path urdf = context.controller.RobotUrdfPath();
  const auto file = ResolveRobotAsset(urdf, uri);
  if (!file)
    return {false, "no robot file for '" + uri + "' (package:// or a path relative to the URDF)"};
  std::error_code error;
  const uintmax_t size = std::filesystem::file_size(*file, error);
  if (error || size > kMaxAssetBytes)
    return {false, "robot file '" + uri + "' is unreadable or larger than 64 MiB"};
  return {true, ReadTextFile(file->string())};
}

}  // namespace

WebsocketSession::WebsocketSession(std::shared_ptr<ServerContext> context, Access::Grant grant,
                                   std::string address, const std::string& session_id,
                                   bool foxglove)
    : context_(std::move(context)),
      id_(next_session_id++),
      opened_ns_(common::SteadyNowNs()),
      protocol_(
          grant, [context = context_] { return ReadTextFile(context->controller.RobotUrdfPath()); },
          context_->options.ws_message_limit * kFragmentedLimitFactor),
      grant_(grant),
      pending_(Hub::Topics().size()),
      queue_length_(Hub::Topics().size(), 1),
      throttle_ns_(Hub::Topics().size(), 0),
      last_queued_ns_(Hub::Topics().size(), 0),
      channel_subscription_(Hub::Topics().size(), -1) {
  caller_.address = std::move(address);
  caller_.id = session_id.empty() ? "ws:" + std::to_string(id_) : "session:" + session_id;
  SetCallerRole(grant);
  caller_.transport = "ws";
  if (foxglove) {
    foxglove_ = std::make_unique<FoxgloveProtocol>(
        grant == Access::Grant::kOperator,
        [context = context_] { return ReadTextFile(context->controller.RobotUrdfPath()); },
        [context = context_](const std::string& uri) { return RobotAsset(*context, uri); });
  }
  context_->metrics.WsSessionOpened();
}

WebsocketSession::~WebsocketSession() {
  context_->lease.Release(caller_.id, common::SteadyNowNs());  // its connection dropped
  context_->hub->Leave(this);
  context_->metrics.WsSessionClosed();
}

void WebsocketSession::Fail(beast::error_code ec, const char* what) {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  writer_->Shutdown();
  if (ec == asio::error::operation_aborted || ec == websocket::error::closed ||
      ec == asio::error::eof || ec == asio::error::connection_reset ||
      ec == beast::error::timeout || ec == asio::error::broken_pipe ||
      ec == asio::ssl::error::stream_truncated) {
    return;
  }
  std::cerr << "ws client " << id_ << ": " << what << ": " << ec.message() << "\n";
}

void WebsocketSession::SetCallerRole(Access::Grant grant) {
  caller_.role = grant == Access::Grant::kOperator ? Role::kOperator : Role::kObserver;
  caller_.label = std::string(RoleName(caller_.role)) + " ws:" + std::to_string(id_) + " (" +
                  (caller_.address.empty() ? "local" : caller_.address) + ")";
}

const char* WebsocketSession::RoleNameLocked() const {
  switch (grant_) {
    case Access::Grant::kOperator:
      return "operator";
    case Access::Grant::kObserver:
      return "observer";
    case Access::Grant::kNone:
      break;
  }
  return "unauthenticated";
}

void WebsocketSession::Start() {
  std::string role;
  {
    std::lock_guard lock(mutex_);
    role = RoleNameLocked();
  }
  context_->metrics.CountUpgrade(role == "operator");
  context_->hub->Join(shared_from_this());
  if (foxglove_) return foxglove_->Greet(*this);
  Reply({{"op", "hello"},
         {"role", role},
         {"client", id_},
         {"topics", Hub::Topics()},
         {"subscribed", nlohmann::json::array()}});
}

void WebsocketSession::RefuseOversized() {
  CountBadMessage();
  if (foxglove_) {
    return Reply({{"op", "status"},
                  {"level", 2},
                  {"message", "message larger than " +
                                  std::to_string(context_->options.ws_message_limit) + " bytes"}});
  }
  const nlohmann::json status = protocol_.StatusError(
      nullptr, "too_large",
      "message larger than " + std::to_string(context_->options.ws_message_limit) + " bytes");
  if (!status.is_null()) Reply(status);
}

void WebsocketSession::HandleMessage(const std::string& text, bool was_text) {
  if (foxglove_) return foxglove_->Handle(text, was_text, *this);
  protocol_.Handle(text, was_text, *this);
}

void WebsocketSession::SetChannelSubscription(size_t topic, std::optional<uint32_t> subscription) {
  {
    std::lock_guard lock(mutex_);
    if (topic >= channel_subscription_.size()) return;
    channel_subscription_[topic] = subscription ? static_cast<int64_t>(*subscription) : -1;
  }
  SetSubscription(topic, subscription.has_value(), 0, 1);
}

void WebsocketSession::SendBinary(std::string bytes) {
  auto buffer = std::make_shared<const std::string>(std::move(bytes));
  std::lock_guard lock(mutex_);
  QueueReplyLocked(std::move(buffer), true);
}

void WebsocketSession::SetSubscription(size_t topic, bool on, int64_t throttle_ns,
                                       size_t queue_length) {
  std::lock_guard lock(mutex_);
  if (topic >= pending_.size()) return;
  const uint64_t bit = uint64_t{1} << topic;
  throttle_ns_[topic] = throttle_ns;
  queue_length_[topic] = std::clamp<size_t>(queue_length, 1, RosbridgeProtocol::kMaxQueueLength);
  if (on)
    subscribed_ |= bit;
  else
    subscribed_ &= ~bit;
  // Unsubscribed: nothing stays pending; a shorter queue: its oldest go.
  const size_t keep = on ? queue_length_[topic] : 0;
  while (pending_[topic].size() > keep) {
    pending_[topic].pop_front();
    order_.erase(std::find(order_.begin(), order_.end(), topic));
  }
}

void WebsocketSession::CallService(const std::string& name, const nlohmann::json& args,
                                   std::function<void(const ServiceResult&)> done) {
  const ServiceSpec* spec = FindService(name);
  if (spec == nullptr)
    return done(ServiceResult::Error(404, "unknown_service", "no service '" + name + "'"));
  // The caller as it is now (an auth op may change it while the call waits for a worker).
  asio::post(context_->workers,
             [self = shared_from_this(), spec, args, caller = caller_, done = std::move(done)] {
               done(net::CallService(*spec, args, caller, *self->context_));
             });
}

void WebsocketSession::CountBadMessage() { context_->metrics.CountBadMessage(); }

Access::Check WebsocketSession::Authenticate(const Access::RosAuth& auth) {
  const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  const Access::Check check = context_->access.AuthenticateRosAuth(caller_.address, auth, now_ns);
  if (check.status != 200) {
    AuditRefusal(*context_, caller_.address, "auth", "ws", check.status, check.message);
    return check;
  }
  std::lock_guard lock(mutex_);
  if (grant_ != Access::Grant::kOperator) grant_ = check.grant;
  SetCallerRole(grant_);
  return check;
}

void WebsocketSession::Reply(const nlohmann::json& message) {
  auto buffer = std::make_shared<const std::string>(
      message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  std::lock_guard lock(mutex_);
  QueueReplyLocked(std::move(buffer), false);
}

void WebsocketSession::QueueReplyLocked(std::shared_ptr<const std::string> buffer, bool binary) {
  if (closed_) return;
  if (replies_.size() >= kMaxReplies) {
    replies_.pop_front();
    ++drops_;
    context_->hub->CountDrop();
  }
  replies_.emplace_back(std::move(buffer), binary);
  ScheduleWriteLocked();
}

bool WebsocketSession::Subscribed(const std::string& topic) const {
  const int index = Hub::TopicIndex(topic);
  std::lock_guard lock(mutex_);
  return !closed_ && index >= 0 && (subscribed_ & (uint64_t{1} << index)) != 0;
}

nlohmann::json WebsocketSession::Stats() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> subscribed;
  for (size_t i = 0; i < Hub::Topics().size(); ++i) {
    if ((subscribed_ & (uint64_t{1} << i)) != 0) subscribed.push_back(Hub::Topics()[i]);
  }
  return {{"id", id_},
          {"role", RoleNameLocked()},
          {"subscribed", subscribed},
          {"sent", sent_},
          {"drops", drops_},
          {"queued", order_.size()},
          {"replies_queued", replies_.size()}};
}

}  // namespace teleop::server::net
