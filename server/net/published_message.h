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
  /// A JSON topic message published by Hub::Publish: where its "msg" object starts in
  /// `buffer` (it ends one byte before the buffer does); 0: not such a message.
  uint32_t msg_offset = 0;
  /// The message's stamp on the Unix epoch (ns): its header's, else when it was published.
  int64_t epoch_ns = 0;
};

}  // namespace teleop::server::net
