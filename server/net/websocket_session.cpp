#include "server/net/websocket_session.h"

#include <atomic>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl/error.hpp>
#include <iostream>

#include "common/steady_clock.h"
#include "server/api/services.h"
#include "server/net/rest_routes.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

std::atomic<uint64_t> next_session_id{1};

}  // namespace

WebsocketSession::WebsocketSession(std::shared_ptr<ServerContext> context, bool control,
                                   std::string address, const std::string& session_id)
    : context_(std::move(context)),
      control_(control),
      id_(next_session_id++),
      pending_(Hub::Topics().size()) {
  caller_.role = control ? Role::kOperator : Role::kObserver;
  caller_.address = std::move(address);
  caller_.id = session_id.empty() ? "ws:" + std::to_string(id_) : "session:" + session_id;
  caller_.label = std::string(RoleName(caller_.role)) + " ws:" + std::to_string(id_) + " (" +
                  (caller_.address.empty() ? "local" : caller_.address) + ")";
  caller_.transport = "ws";
  for (const auto& topic : Hub::DefaultTopics())
    subscribed_ |= uint64_t{1} << Hub::TopicIndex(topic);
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

void WebsocketSession::Start() {
  context_->metrics.CountUpgrade(control_);
  context_->hub->Join(shared_from_this());
  Reply({{"op", "hello"},
         {"role", control_ ? "operator" : "observer"},
         {"client", id_},
         {"topics", Hub::Topics()},
         {"subscribed", Hub::DefaultTopics()}});
}

void WebsocketSession::HandleMessage(const std::string& text, bool was_text) {
  if (!was_text) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "binary_not_supported", "client messages are JSON text frames");
  }
  if (!IsValidUtf8(text)) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "bad_utf8", "text message is not valid UTF-8");
  }
  if (JsonNestingDepth(text) > kMaxJsonDepth) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "too_deep",
                      "message nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  const nlohmann::json request = nlohmann::json::parse(text, nullptr, false);
  if (request.is_discarded()) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "bad_json", "message is not valid JSON (UTF-8)");
  }
  const nlohmann::json id =
      request.is_object() && request.contains("id") ? request["id"] : nlohmann::json();
  if (!request.is_object() || !request.contains("op") || !request["op"].is_string()) {
    context_->metrics.CountBadMessage();
    return ReplyError(id, "bad_request", "message must be an object with a string 'op'");
  }
  const std::string op = request["op"];
  if (op == "subscribe" || op == "unsubscribe") {
    if (!request.contains("topic") || !request["topic"].is_string()) {
      context_->metrics.CountBadMessage();
      return ReplyError(id, "bad_request", "'" + op + "' needs a string 'topic'");
    }
    const std::string topic = request["topic"];
    const int index = Hub::TopicIndex(topic);
    if (index < 0) {
      context_->metrics.CountBadMessage();
      return ReplyError(id, "unknown_topic", "no topic '" + topic + "'");
    }
    {
      std::lock_guard lock(mutex_);
      const uint64_t bit = uint64_t{1} << index;
      if (op == "subscribe") {
        subscribed_ |= bit;
      } else {
        subscribed_ &= ~bit;
        if (pending_[static_cast<size_t>(index)].buffer) {
          pending_[static_cast<size_t>(index)] = {};
          std::erase(order_, static_cast<size_t>(index));
        }
      }
    }
    nlohmann::json ack = {{"op", op == "subscribe" ? "subscribed" : "unsubscribed"},
                          {"topic", topic}};
    if (!id.is_null()) ack["id"] = id;
    return Reply(ack);
  }
  if (op == "call_service") return HandleCall(request, id);
  context_->metrics.CountBadMessage();
  ReplyError(id, "unknown_op", "unknown op '" + op + "' (subscribe, unsubscribe, call_service)");
}

void WebsocketSession::HandleCall(const nlohmann::json& request, const nlohmann::json& id) {
  if (!request.contains("service") || !request["service"].is_string()) {
    context_->metrics.CountBadMessage();
    return ReplyError(id, "bad_request", "'call_service' needs a string 'service'");
  }
  const nlohmann::json args = request.value("args", nlohmann::json::object());
  if (!args.is_object()) {
    context_->metrics.CountBadMessage();
    return ReplyError(id, "bad_request", "'args' must be an object");
  }
  const std::string service = request["service"];
  auto respond = [self = shared_from_this(), id, service](const ServiceResult& result) {
    nlohmann::json response = {{"op", "service_response"},  {"id", id},
                               {"service", service},        {"status", result.status},
                               {"ok", result.status < 300}, {"result", result.body}};
    self->Reply(response);
  };
  // The table's names ("estop") and its ROS names ("/estop", "/bh4/state/get") alike.
  const ServiceSpec* spec = ResolveService(service);
  if (spec == nullptr)
    return respond(ServiceResult::Error(404, "unknown_service", "no service '" + service + "'"));
  asio::post(context_->workers, [context = context_, spec, args, caller = caller_, respond]() {
    respond(CallService(*spec, args, caller, *context));
  });
}

void WebsocketSession::ReplyError(const nlohmann::json& id, const std::string& code,
                                  const std::string& message) {
  nlohmann::json reply = {{"op", "error"}, {"error", {{"code", code}, {"message", message}}}};
  if (!id.is_null()) reply["id"] = id;
  Reply(reply);
}

void WebsocketSession::Reply(const nlohmann::json& message) {
  auto buffer = std::make_shared<const std::string>(
      message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  std::lock_guard lock(mutex_);
  if (closed_) return;
  if (replies_.size() >= kMaxReplies) {
    replies_.pop_front();
    ++drops_;
    context_->hub->CountDrop();
  }
  replies_.push_back(std::move(buffer));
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
          {"role", control_ ? "operator" : "observer"},
          {"subscribed", subscribed},
          {"sent", sent_},
          {"drops", drops_},
          {"queued", order_.size()},
          {"replies_queued", replies_.size()}};
}

}  // namespace teleop::server::net
