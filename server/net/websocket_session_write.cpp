// The write side of a WebsocketSession: its queue and what its WsBatchWriter takes from it.
#include <algorithm>
#include <boost/asio/post.hpp>
#include <chrono>

#include "server/net/hub.h"
#include "server/net/websocket_session.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace asio = boost::asio;

void WebsocketSession::Deliver(std::span<const PublishedMessage> messages) {
  std::unique_lock lock(mutex_);
  if (closed_) return;
  for (const PublishedMessage& message : messages) {
    if (message.topic >= pending_.size() || (subscribed_ & (uint64_t{1} << message.topic)) == 0)
      continue;
    // rosbridge throttle_rate: at most one message of the topic per throttle interval.
    const int64_t throttle = throttle_ns_[message.topic];
    if (throttle > 0 && message.published_ns - last_queued_ns_[message.topic] < throttle) continue;
    last_queued_ns_[message.topic] = message.published_ns;
    std::deque<PublishedMessage>& queue = pending_[message.topic];
    if (queue.size() >= queue_length_[message.topic]) {
      ++drops_;
      context_->hub->CountDrop();
      if (queue_length_[message.topic] == 1) {  // the newest only: it takes the old one's place
        queue.front() = message;
        continue;
      }
      queue.pop_front();
      order_.erase(std::find(order_.begin(), order_.end(), message.topic));
    }
    queue.push_back(message);
    order_.push_back(message.topic);
  }
  if (writing_ || (order_.empty() && replies_.empty())) return;
  writing_ = true;
  lock.unlock();
  writer_->WriteNow();
}

void WebsocketSession::ScheduleWriteLocked() {
  if (writing_) return;
  writing_ = true;
  writer_->Write();
}

bool WebsocketSession::TakeBatch(std::vector<WsOutgoing>& batch) {
  batch.clear();
  std::lock_guard lock(mutex_);
  if (closed_ || (order_.empty() && replies_.empty())) {
    writing_ = false;
    return false;
  }
  for (auto& [reply, binary] : replies_) batch.push_back({std::move(reply), binary});
  replies_.clear();
  for (const size_t topic : order_) {
    PublishedMessage slot = std::move(pending_[topic].front());
    pending_[topic].pop_front();
    if (!foxglove_) {
      batch.push_back({std::move(slot.buffer), slot.binary, topic, slot.published_ns});
    } else if (channel_subscription_[topic] >= 0 && slot.msg_offset > 0 &&
               slot.buffer->size() > slot.msg_offset) {
      // Foxglove message data: the message's own JSON, framed with the subscription id.
      const std::string_view msg =
          std::string_view(*slot.buffer)
              .substr(slot.msg_offset, slot.buffer->size() - slot.msg_offset - 1);
      batch.push_back(
          {std::make_shared<const std::string>(FoxgloveProtocol::MessageFrame(
               static_cast<uint32_t>(channel_subscription_[topic]), slot.epoch_ns, msg)),
           true, topic, slot.published_ns});
    }
  }
  order_.clear();
  sent_ += batch.size();
  if (batch.empty()) {  // nothing a Foxglove client can take
    writing_ = false;
    return false;
  }
  return true;
}

void WebsocketSession::BatchWritten(const std::vector<WsOutgoing>& batch) {
  const auto& on_written = context_->options.on_written;
  for (const auto& message : batch) {
    context_->hub->CountSent();
    if (on_written && message.published_ns != 0)
      on_written(Hub::Topics()[message.topic], message.published_ns);
  }
}

void WebsocketSession::WriteFailed(beast::error_code ec) { Fail(ec, "write"); }

bool WebsocketSession::CloseIfStalled(int64_t now_ns, int64_t limit_ns) {
  bool overdue = false;
  {
    std::lock_guard lock(mutex_);
    overdue =
        grant_ == Access::Grant::kNone && !closed_ &&
        now_ns - opened_ns_ > std::chrono::nanoseconds(context_->options.ws_auth_deadline).count();
    if (overdue) closed_ = true;
  }
  if (overdue) {
    CloseSocket();  // it never authenticated
    return false;
  }
  if (!writer_->TakeStall(now_ns, limit_ns)) return false;
  context_->hub->CountWriteTimeout();
  CloseSocket();
  return true;
}

}  // namespace teleop::server::net
