// The write side of a WebsocketSession: its queue, the batches and the write gate with
// Beast's own frames.
#include <sys/socket.h>

#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <chrono>

#include "server/net/hub.h"
#include "common/steady_clock.h"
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
    PublishedMessage& slot = pending_[message.topic];
    if (slot.buffer) {
      ++drops_;
      context_->hub->CountDrop();
    } else {
      order_.push_back(message.topic);
    }
    slot = message;
  }
  if (!order_.empty() || !replies_.empty()) WriteNowLocked(lock);
}

void WebsocketSession::ScheduleWriteLocked() {
  if (writing_) return;
  writing_ = true;
  asio::post(ws_.get_executor(), [self = shared_from_this()] { self->WriteNext(); });
}

void WebsocketSession::WriteNowLocked(std::unique_lock<std::mutex>& lock) {
  if (writing_) return;
  if (direct_fd_ < 0) return ScheduleWriteLocked();
  writing_ = true;
  if (!TakeBatchLocked()) {
    writing_ = false;
    return;
  }
  lock.unlock();
  SendNow();
}

bool WebsocketSession::TakeBatchLocked() {
  batch_.clear();
  for (auto& reply : replies_) batch_.push_back({std::move(reply)});
  replies_.clear();
  for (const size_t topic : order_) {
    PublishedMessage& slot = pending_[topic];
    batch_.push_back({std::move(slot.buffer), slot.binary, topic, slot.published_ns});
    slot = {};
  }
  order_.clear();
  sent_ += batch_.size();
  return !batch_.empty();
}

size_t WebsocketSession::FrameMessages() {
  batch_buffers_.clear();
  size_t total = 0;
  for (auto& message : batch_) {
    const size_t header =
        EncodeFrameHeader(message.binary, message.buffer->size(), message.header.data());
    batch_buffers_.emplace_back(message.header.data(), header);
    batch_buffers_.emplace_back(message.buffer->data(), message.buffer->size());
    total += header + message.buffer->size();
  }
  return total;
}

void WebsocketSession::SendNow() {
  if (!ws_.next_layer().TryBeginBatch()) {  // a pong, ping or close frame goes first
    return asio::post(ws_.get_executor(), [self = shared_from_this()] { self->WriteBatch(); });
  }
  const size_t total = FrameMessages();
  write_started_ns_.store(common::SteadyNowNs(), std::memory_order_relaxed);
  iovecs_.clear();
  for (const auto& piece : batch_buffers_)
    iovecs_.push_back({const_cast<void*>(piece.data()), piece.size()});
  msghdr message{};
  message.msg_iov = iovecs_.data();
  message.msg_iovlen = iovecs_.size();
  const ssize_t sent = ::sendmsg(direct_fd_, &message, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent == static_cast<ssize_t>(total)) return FinishSend();
  if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
    const beast::error_code ec(errno, boost::system::system_category());
    return asio::post(ws_.get_executor(), [self = shared_from_this(), ec] { self->OnWrite(ec, 0); });
  }
  // The socket took only part of it (or nothing): the rest goes on as an async_write.
  size_t done = sent > 0 ? static_cast<size_t>(sent) : 0;
  size_t whole = 0;  // buffers written completely
  while (done > 0 && batch_buffers_[whole].size() <= done) done -= batch_buffers_[whole++].size();
  batch_buffers_.erase(batch_buffers_.begin(), batch_buffers_.begin() + static_cast<long>(whole));
  if (done > 0) batch_buffers_.front() += done;
  asio::post(ws_.get_executor(), [self = shared_from_this()] { self->WriteOut(); });
}

void WebsocketSession::FinishSend() {
  write_started_ns_.store(0, std::memory_order_relaxed);
  if (ws_.next_layer().EndBatch())
    asio::post(ws_.get_executor(),
              [self = shared_from_this()] { self->ws_.next_layer().WakeBeast(); });
  CountBatch();
  std::lock_guard lock(mutex_);
  writing_ = false;
  if (!closed_ && (!order_.empty() || !replies_.empty())) ScheduleWriteLocked();
}

void WebsocketSession::CountBatch() {
  for (const auto& message : batch_) {
    context_->hub->CountSent();
    if (message.published_ns != 0)
      context_->hub->RecordWriteLatency(message.topic, message.published_ns);
  }
  batch_.clear();
}

void WebsocketSession::WriteNext() {
  {
    std::lock_guard lock(mutex_);
    if (closed_ || !TakeBatchLocked()) {
      writing_ = false;
      return;
    }
  }
  WriteBatch();
}

void WebsocketSession::WriteBatch() {
  if (!ws_.next_layer().TryBeginBatch()) {  // a pong, ping or close frame goes first
    return ws_.next_layer().WaitForBeast(
        [self = shared_from_this()](beast::error_code) { self->WriteBatch(); });
  }
  FrameMessages();
  write_started_ns_.store(common::SteadyNowNs(), std::memory_order_relaxed);
  WriteOut();
}

void WebsocketSession::WriteOut() {
  asio::async_write(ws_.next_layer().next_layer(), batch_buffers_,
                   beast::bind_front_handler(&WebsocketSession::OnWrite, shared_from_this()));
}

void WebsocketSession::OnWrite(beast::error_code ec, size_t) {
  write_started_ns_.store(0, std::memory_order_relaxed);
  if (ws_.next_layer().EndBatch()) ws_.next_layer().WakeBeast();
  if (ec) {
    batch_.clear();
    return Fail(ec, "write");
  }
  CountBatch();
  WriteNext();
}

bool WebsocketSession::CloseIfStalled(int64_t now_ns, int64_t limit_ns) {
  const int64_t started = write_started_ns_.load(std::memory_order_relaxed);
  if (started == 0 || now_ns - started <= limit_ns) return false;
  write_started_ns_.store(0, std::memory_order_relaxed);
  context_->hub->CountWriteTimeout();
  asio::post(ws_.get_executor(), [self = shared_from_this()] {
    {
      std::lock_guard lock(self->mutex_);
      self->closed_ = true;
    }
    beast::error_code ignored;
    auto& socket = beast::get_lowest_layer(self->ws_).socket();
    socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  });
  return true;
}

}  // namespace teleop::server::net
