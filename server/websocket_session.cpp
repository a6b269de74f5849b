#include "server/websocket_session.h"

#include <atomic>
#include <iostream>

#include <boost/asio/post.hpp>

#include "server/rest_routes.h"

namespace teleop::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;

namespace {

std::atomic<uint64_t> next_session_id{1};
constexpr size_t kReadChunk = 16 * 1024;
constexpr size_t kHardMessageLimit = 64 * 1024 * 1024;  // beyond this the protocol closes

}  // namespace

WebsocketSession::WebsocketSession(net::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context,
                                   bool control)
    : ws_(std::move(socket)), context_(std::move(context)), control_(control), id_(next_session_id++) {
  for (const auto& topic : Hub::DefaultTopics()) subscribed_.insert(topic);
}

WebsocketSession::~WebsocketSession() { context_->hub->Leave(this); }

void WebsocketSession::Fail(beast::error_code ec, const char* what) {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  if (ec == net::error::operation_aborted || ec == websocket::error::closed || ec == net::error::eof ||
      ec == net::error::connection_reset || ec == beast::error::timeout || ec == net::error::broken_pipe) {
    return;
  }
  std::cerr << "ws client " << id_ << ": " << what << ": " << ec.message() << "\n";
}

void WebsocketSession::Run(http::request<http::string_body> request) {
  beast::get_lowest_layer(ws_).expires_never();
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(http::field::server, "bh4-teleop"); }));
  ws_.read_message_max(kHardMessageLimit);
  ws_.async_accept(request, beast::bind_front_handler(&WebsocketSession::OnAccept, shared_from_this()));
}

void WebsocketSession::OnAccept(beast::error_code ec) {
  if (ec) return Fail(ec, "accept");
  context_->metrics.CountUpgrade(control_);
  context_->hub->Join(shared_from_this());
  Reply({{"op", "hello"},
         {"role", control_ ? "operator" : "observer"},
         {"client", id_},
         {"topics", Hub::Topics()},
         {"subscribed", Hub::DefaultTopics()}});
  DoRead();
}

void WebsocketSession::DoRead() {
  ws_.async_read_some(read_buffer_, kReadChunk,
                      beast::bind_front_handler(&WebsocketSession::OnRead, shared_from_this()));
}

void WebsocketSession::OnRead(beast::error_code ec, size_t) {
  if (ec) return Fail(ec, "read");
  // Read in chunks: a message over the limit is discarded as it arrives, then refused.
  if (read_buffer_.size() > context_->options.ws_message_limit) {
    oversized_ = true;
    read_buffer_.clear();
  }
  if (ws_.is_message_done()) {
    if (oversized_) {
      context_->metrics.CountBadMessage();
      ReplyError(nullptr, "too_large",
                 "message larger than " + std::to_string(context_->options.ws_message_limit) + " bytes");
    } else {
      HandleMessage(beast::buffers_to_string(read_buffer_.data()), ws_.got_text());
    }
    oversized_ = false;
    read_buffer_.clear();
  }
  DoRead();
}

void WebsocketSession::HandleMessage(const std::string& text, bool was_text) {
  if (!was_text) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "binary_not_supported", "client messages are JSON text frames");
  }
  const nlohmann::json request = nlohmann::json::parse(text, nullptr, false);
  if (request.is_discarded()) {
    context_->metrics.CountBadMessage();
    return ReplyError(nullptr, "bad_json", "message is not valid JSON (UTF-8)");
  }
  const nlohmann::json id = request.is_object() && request.contains("id") ? request["id"] : nlohmann::json();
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
    if (!Hub::IsTopic(topic)) {
      context_->metrics.CountBadMessage();
      return ReplyError(id, "unknown_topic", "no topic '" + topic + "'");
    }
    {
      std::lock_guard lock(mutex_);
      if (op == "subscribe") {
        subscribed_.insert(topic);
      } else {
        subscribed_.erase(topic);
        if (pending_.erase(topic) > 0) std::erase(order_, topic);
      }
    }
    nlohmann::json ack = {{"op", op == "subscribe" ? "subscribed" : "unsubscribed"}, {"topic", topic}};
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
    nlohmann::json response = {{"op", "service_response"}, {"id", id},
                               {"service", service},       {"status", result.status},
                               {"ok", result.status < 300}, {"result", result.body}};
    self->Reply(response);
  };
  if (!IsReadOnlyService(service) && !control_) {
    return respond(ServiceResult::Error(403, "forbidden", "service '" + service + "' needs the operator role"));
  }
  net::post(context_->workers, [context = context_, service, args, respond]() {
    ServiceResult result;
    try {
      result = context->controller.Call(service, args);
    } catch (const std::exception& e) {
      result = ServiceResult::Error(500, "internal", e.what());
    }
    respond(result);
  });
}

void WebsocketSession::ReplyError(const nlohmann::json& id, const std::string& code, const std::string& message) {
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

void WebsocketSession::Enqueue(const std::string& topic, std::shared_ptr<const std::string> buffer, bool binary) {
  std::lock_guard lock(mutex_);
  if (closed_ || !subscribed_.contains(topic)) return;
  const auto it = pending_.find(topic);
  if (it != pending_.end()) {
    it->second = {std::move(buffer), binary};
    ++drops_;
    context_->hub->CountDrop();
  } else {
    pending_.emplace(topic, Pending{std::move(buffer), binary});
    order_.push_back(topic);
  }
  ScheduleWriteLocked();
}

void WebsocketSession::ScheduleWriteLocked() {
  if (writing_) return;
  writing_ = true;
  net::post(ws_.get_executor(), [self = shared_from_this()] { self->WriteNext(); });
}

void WebsocketSession::WriteNext() {
  bool binary = false;
  {
    std::lock_guard lock(mutex_);
    if (closed_) {
      writing_ = false;
      return;
    }
    if (!replies_.empty()) {
      in_flight_ = std::move(replies_.front());
      replies_.pop_front();
    } else if (!order_.empty()) {
      const auto it = pending_.find(order_.front());
      order_.pop_front();
      in_flight_ = std::move(it->second.buffer);
      binary = it->second.binary;
      pending_.erase(it);
    } else {
      writing_ = false;
      return;
    }
    ++sent_;
  }
  ws_.binary(binary);
  ws_.async_write(net::buffer(*in_flight_), beast::bind_front_handler(&WebsocketSession::OnWrite,
                                                                      shared_from_this()));
}

void WebsocketSession::OnWrite(beast::error_code ec, size_t) {
  in_flight_.reset();
  if (ec) return Fail(ec, "write");
  context_->hub->CountSent();
  WriteNext();
}

bool WebsocketSession::Subscribed(const std::string& topic) const {
  std::lock_guard lock(mutex_);
  return !closed_ && subscribed_.contains(topic);
}

nlohmann::json WebsocketSession::Stats() const {
  std::lock_guard lock(mutex_);
  return {{"id", id_},
          {"role", control_ ? "operator" : "observer"},
          {"subscribed", subscribed_},
          {"sent", sent_},
          {"drops", drops_},
          {"queued", pending_.size()},
          {"replies_queued", replies_.size()}};
}

}  // namespace teleop::server
