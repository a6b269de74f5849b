#include "server/net/ws_batch_writer.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>

#include "common/steady_clock.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace asio = boost::asio;

void WsBatchWriter::WriteNext() {
  if (source_.TakeBatch(batch_)) WriteBatch();
}

void WsBatchWriter::Finished() {
  source_.BatchWritten(batch_);
  batch_.clear();
  WriteNext();
}

void WsBatchWriter::Failed(beast::error_code ec) {
  batch_.clear();
  source_.WriteFailed(ec);
}

void WsBatchWriter::MarkStarted() {
  write_started_ns_.store(common::SteadyNowNs(), std::memory_order_relaxed);
}

bool WsBatchWriter::TakeStall(int64_t now_ns, int64_t limit_ns) {
  int64_t started = write_started_ns_.load(std::memory_order_relaxed);
  if (started == 0 || now_ns - started <= limit_ns) return false;
  return write_started_ns_.compare_exchange_strong(started, 0, std::memory_order_relaxed);
}

namespace {

/// A writer on one stream: Write() posts to its strand.
template <class NextLayer>
class StrandBatchWriter : public WsBatchWriter {
 public:
  void Write() override {
    asio::post(ws_.get_executor(), [keep = source_.KeepAlive(), this] { WriteNext(); });
  }

 protected:
  StrandBatchWriter(WsStream<NextLayer>& ws, WsBatchSource& source)
      : WsBatchWriter(source), ws_(ws) {}
  WsStream<NextLayer>& ws_;
};

/// Beast's path: each message one async_write of the stream, on the strand.
template <class NextLayer>
class BeastBatchWriter final : public StrandBatchWriter<NextLayer> {
 public:
  BeastBatchWriter(WsStream<NextLayer>& ws, WsBatchSource& source)
      : StrandBatchWriter<NextLayer>(ws, source) {
    ws.auto_fragment(false);  // one frame a message, as the direct send writes them
  }

 private:
  void WriteBatch() override {
    this->MarkStarted();
    next_ = 0;
    WriteMessage();
  }
  void WriteMessage() {
    const WsOutgoing& message = this->batch_[next_];
    this->ws_.binary(message.binary);
    this->ws_.async_write(asio::buffer(*message.buffer),
                          [keep = this->source_.KeepAlive(), this](beast::error_code ec, size_t) {
                            if (ec) {
                              this->MarkIdle();
                              return this->Failed(ec);
                            }
                            if (++next_ < this->batch_.size()) return WriteMessage();
                            this->MarkIdle();
                            this->Finished();
                          });
  }

  size_t next_ = 0;  // the message of batch_ being written
};

/// The direct send: the batch framed here, one non-blocking sendmsg() from the calling
/// thread on a second descriptor of the socket, the rest as an async_write on the strand.
class DirectBatchWriter final : public StrandBatchWriter<PlainStream> {
 public:
  // `fd`: a second descriptor of the socket, for sends off the strand. Beast may close its
  // own at any time on the strand; this one stays valid (never reused) until destruction.
  DirectBatchWriter(WsStream<PlainStream>& ws, WsBatchSource& source, int fd)
      : StrandBatchWriter<PlainStream>(ws, source), fd_(fd) {}
  ~DirectBatchWriter() override { ::close(fd_); }
  void WriteNow() override {
    if (source_.TakeBatch(batch_)) SendNow();
  }
  // The peer sees the end now, not only when the last reference to the session goes.
  void Shutdown() override { ::shutdown(fd_, SHUT_RDWR); }

 private:
  using Header = std::array<unsigned char, kMaxFrameHeader>;

  // batch_ -> buffers_ with frame headers; returns the byte count.
  size_t FrameMessages() {
    headers_.resize(batch_.size());
    buffers_.clear();
    size_t total = 0;
    for (size_t i = 0; i < batch_.size(); ++i) {
      const std::string& payload = *batch_[i].buffer;
      const size_t header = EncodeFrameHeader(batch_[i].binary, payload.size(), headers_[i].data());
      buffers_.emplace_back(headers_[i].data(), header);
      buffers_.emplace_back(payload.data(), payload.size());
      total += header + payload.size();
    }
    return total;
  }

  void SendNow() {
    if (!ws_.next_layer().TryBeginBatch()) {  // a pong, ping or close frame goes first
      return asio::post(ws_.get_executor(), [keep = source_.KeepAlive(), this] { WriteBatch(); });
    }
    const size_t total = FrameMessages();
    MarkStarted();
    iovecs_.clear();
    for (const auto& piece : buffers_)
      iovecs_.push_back({const_cast<void*>(piece.data()), piece.size()});
    msghdr message{};
    message.msg_iov = iovecs_.data();
    message.msg_iovlen = iovecs_.size();
    const ssize_t sent = ::sendmsg(fd_, &message, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (sent == static_cast<ssize_t>(total)) return FinishSend();
    if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      const beast::error_code ec(errno, boost::system::system_category());
      return asio::post(ws_.get_executor(),
                        [keep = source_.KeepAlive(), this, ec] { OnWrite(ec, 0); });
    }
    // The socket took only part of it (or nothing): the rest goes on as an async_write.
    size_t done = sent > 0 ? static_cast<size_t>(sent) : 0;
    size_t whole = 0;  // buffers written completely
    while (done > 0 && buffers_[whole].size() <= done) done -= buffers_[whole++].size();
    buffers_.erase(buffers_.begin(), buffers_.begin() + static_cast<long>(whole));
    if (done > 0) buffers_.front() += done;
    asio::post(ws_.get_executor(), [keep = source_.KeepAlive(), this] { WriteOut(); });
  }

  // After a SendNow() that wrote everything, on the sender's thread.
  void FinishSend() {
    MarkIdle();
    if (ws_.next_layer().EndBatch())
      asio::post(ws_.get_executor(),
                 [keep = source_.KeepAlive(), this] { ws_.next_layer().WakeBeast(); });
    source_.BatchWritten(batch_);
    if (source_.TakeBatch(batch_))  // more came meanwhile: it goes from the strand
      asio::post(ws_.get_executor(), [keep = source_.KeepAlive(), this] { WriteBatch(); });
  }

  void WriteBatch() override {
    if (!ws_.next_layer().TryBeginBatch()) {  // a pong, ping or close frame goes first
      return ws_.next_layer().WaitForBeast(
          [keep = source_.KeepAlive(), this](beast::error_code) { WriteBatch(); });
    }
    FrameMessages();
    MarkStarted();
    WriteOut();
  }

  void WriteOut() {
    asio::async_write(ws_.next_layer().next_layer(), buffers_,
                      [keep = source_.KeepAlive(), this](beast::error_code ec, size_t bytes) {
                        OnWrite(ec, bytes);
                      });
  }

  void OnWrite(beast::error_code ec, size_t) {
    MarkIdle();
    if (ws_.next_layer().EndBatch()) ws_.next_layer().WakeBeast();
    if (ec) return Failed(ec);
    Finished();
  }

  const int fd_;
  std::vector<Header> headers_;
  std::vector<asio::const_buffer> buffers_;  // what of the batch is still to be written
  std::vector<iovec> iovecs_;
};

}  // namespace

template <class NextLayer>
std::unique_ptr<WsBatchWriter> WsBatchWriter::Make(bool direct_send, WsStream<NextLayer>& ws,
                                                   WsBatchSource& source) {
  if constexpr (!kIsTls<NextLayer>) {
    if (direct_send) {
      const int fd =
          ::fcntl(beast::get_lowest_layer(ws).socket().native_handle(), F_DUPFD_CLOEXEC, 0);
      if (fd >= 0) return std::make_unique<DirectBatchWriter>(ws, source, fd);
    }
  }
  return std::make_unique<BeastBatchWriter<NextLayer>>(ws, source);
}

template std::unique_ptr<WsBatchWriter> WsBatchWriter::Make<PlainStream>(bool,
                                                                         WsStream<PlainStream>&,
                                                                         WsBatchSource&);
template std::unique_ptr<WsBatchWriter> WsBatchWriter::Make<TlsStream>(bool, WsStream<TlsStream>&,
                                                                       WsBatchSource&);

}  // namespace teleop::server::net
