// Fuzzes WebsocketSession::HandleMessage: the parse and dispatch of client messages
// (subscribe / unsubscribe / call_service with args) into the real in-process system.
// Input: byte 0 bit 0 = text frame, bit 1 = operator role, bit 2 = the Foxglove protocol
// instead of rosbridge; the rest is one or more messages separated by "\n--\n". No socket is
// opened: the session's socket is never connected and its io_context never runs, so replies stay
// queued where Stats() counts them.
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "server/net/websocket_connection.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

constexpr size_t kMaxMessages = 32;  // below WebsocketSession::kMaxReplies: every reply is kept

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  teleop::fuzz::FuzzServer& server = teleop::fuzz::Server();
  const bool was_text = (data[0] & 1) != 0;
  const bool control = (data[0] & 2) != 0;
  const bool foxglove = (data[0] & 4) != 0;
  std::vector<std::string> messages = teleop::fuzz::SplitInput(data + 1, size - 1, "\n--\n");
  if (messages.size() > kMaxMessages) messages.resize(kMaxMessages);
  {
    boost::asio::io_context io;
    auto session = teleop::server::net::MakePlainWebsocketSession(
        boost::asio::ip::tcp::socket(io), server.context, control, foxglove);
    for (const std::string& message : messages) session->HandleMessage(message, was_text);
    server.DrainWorkers();  // service calls answer from the worker pool
    // Contract (websocket_session.h): every rosbridge client message gets exactly one reply
    // (a Foxglove subscribe has none, or one status per refused subscription).
    const size_t replies = session->Stats()["replies_queued"].get<size_t>();
    if (!foxglove && replies != messages.size()) {
      fprintf(stderr, "ws_message: %zu messages but %zu replies\n", messages.size(), replies);
      abort();
    }
  }
  server.controller->Reset();
  return 0;
}
