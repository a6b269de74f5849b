#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace teleop::server::net {

/// One message on its way from the hub to the sessions: serialized once, its buffer
/// shared by every session that sends it.
struct PublishedMessage {
  size_t topic = 0;  ///< index into Hub::Topics()
  std::shared_ptr<const std::string> buffer;
  bool binary = false;       ///< a binary WebSocket frame (camera images), else text
  int64_t published_ns = 0;  ///< steady clock ns when the hub got it
};

}  // namespace teleop::server::net
