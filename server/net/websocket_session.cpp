#include "server/net/websocket_session.h"

#include <atomic>
#include <boost/asio/post.hpp>
#include <iostream>

#include "server/api/services.h"
#include "server/net/rest_routes.h"
#include "server/net/rosapi.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

std::atomic<uint64_t> next_session_id{1};
constexpr size_t kReadChunk = 16 * 1024;
constexpr size_t kFragmentedLimitFactor = 16;  // a fragmented message: 16 x the frame limit

}  // namespace

WebsocketSession::WebsocketSession(asio::ip::tcp::socket&& socket,
                                   std::shared_ptr<ServerContext> context, bool control)
    : ws_(std::move(socket)),
      context_(std::move(context)),
      control_(control),
      id_(next_session_id++),
      protocol_(
          control, [context = context_] { return ReadTextFile(context->controller.RobotUrdfPath()); },
          context_->options.ws_message_limit * kFragmentedLimitFactor),
      writer_(WsBatchWriter::Make(context_->options.ws_direct_send, ws_, *this)),
      pending_(Hub::Topics().size()),
      throttle_ns_(Hub::Topics().size(), 0),
      last_queued_ns_(Hub::Topics().size(), 0) {
  context_->metrics.WsSessionOpened();
}

WebsocketSession::~WebsocketSession() {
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
      ec == asio::error::eof || ec == asio::error::connection_reset || ec == beast::error::timeout ||
      ec == asio::error::broken_pipe) {
    return;
  }
  std::cerr << "ws client " << id_ << ": " << what << ": " << ec.message() << "\n";
}

void WebsocketSession::Run(http::request<http::string_body> request) {
  beast::get_lowest_layer(ws_).expires_never();
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = context_->options.request_timeout;
  timeouts.idle_timeout = context_->options.ws_idle_timeout;
  // A quiet observer is kept: Beast pings at half the idle timeout and closes only a peer
  // that answers nothing (browsers answer pings by themselves).
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(http::field::server, "bh4-teleop"); }));
  // No protocol limit (Beast would close with 1009): OnRead discards an oversized message
  // chunk by chunk as it arrives and answers it with a JSON error.
  ws_.read_message_max(0);
  ws_.async_accept(request,
                   beast::bind_front_handler(&WebsocketSession::OnAccept, shared_from_this()));
}

void WebsocketSession::OnAccept(beast::error_code ec) {
  if (ec) return Fail(ec, "accept");
  context_->metrics.CountUpgrade(control_);
  context_->hub->Join(shared_from_this());
  Reply({{"op", "hello"},
         {"role", control_ ? "operator" : "observer"},
         {"client", id_},
         {"topics", Hub::Topics()},
         {"subscribed", nlohmann::json::array()}});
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
    const bool was_text = ws_.next_layer().scanner().PopWasText();
    if (oversized_) {
      CountBadMessage();
      const nlohmann::json status = protocol_.StatusError(
          nullptr, "too_large",
          "message larger than " + std::to_string(context_->options.ws_message_limit) + " bytes");
      if (!status.is_null()) Reply(status);
    } else {
      HandleMessage(beast::buffers_to_string(read_buffer_.data()), was_text);
    }
    oversized_ = false;
    read_buffer_.clear();
    if (read_buffer_.capacity() > 4 * kReadChunk) read_buffer_.shrink_to_fit();
  }
  DoRead();
}

void WebsocketSession::HandleMessage(const std::string& text, bool was_text) {
  protocol_.Handle(text, was_text, *this);
}

void WebsocketSession::SetSubscription(size_t topic, bool on, int64_t throttle_ns) {
  std::lock_guard lock(mutex_);
  if (topic >= pending_.size()) return;
  const uint64_t bit = uint64_t{1} << topic;
  throttle_ns_[topic] = throttle_ns;
  if (on) {
    subscribed_ |= bit;
    return;
  }
  subscribed_ &= ~bit;
  if (pending_[topic].buffer) {
    pending_[topic] = {};
    std::erase(order_, topic);
  }
}

void WebsocketSession::CallService(const std::string& name, const nlohmann::json& args,
                                   std::function<void(const ServiceResult&)> done) {
  asio::post(context_->workers, [self = shared_from_this(), name, args, done = std::move(done)] {
    ServiceResult result;
    try {
      result = self->context_->controller.Call(name, args);
    } catch (const std::exception& e) {
      result = ServiceResult::Error(500, "internal", e.what());
    }
    done(result);
  });
}

void WebsocketSession::CountBadMessage() { context_->metrics.CountBadMessage(); }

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
