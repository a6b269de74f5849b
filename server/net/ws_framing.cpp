#include "server/net/ws_framing.h"

namespace teleop::server::net {

void WsFrameScanner::Scan(unsigned char* data, size_t size) {
  size_t i = 0;
  while (i < size) {
    switch (state_) {
      case State::kPayload: {
        const size_t take = static_cast<size_t>(std::min<uint64_t>(payload_left_, size - i));
        i += take;
        payload_left_ -= take;
        if (payload_left_ == 0) state_ = State::kFirst;
        break;
      }
      case State::kFirst: {
        const unsigned opcode = data[i] & 0x0Fu;
        if (opcode == 1)
          data[i] = static_cast<unsigned char>((data[i] & 0xF0u) | 2u);  // text -> binary
        if (opcode == 1 || opcode == 2) was_text_.push_back(opcode == 1);
        ++i;
        state_ = State::kLength;
        break;
      }
      case State::kLength: {
        masked_ = (data[i] & 0x80u) != 0;
        const unsigned length = data[i] & 0x7Fu;
        ++i;
        length_ = length;
        if (length >= 126) {
          length_ = 0;
          left_ = length == 126 ? 2 : 8;
          state_ = State::kExtended;
        } else {
          EndOfHeader();
        }
        break;
      }
      case State::kExtended:
        length_ = (length_ << 8) | data[i++];
        if (--left_ == 0) EndOfHeader();
        break;
      case State::kMask:
        ++i;
        if (--left_ == 0) {
          masked_ = false;
          EndOfHeader();
        }
        break;
    }
  }
}

void WsFrameScanner::EndOfHeader() {
  if (masked_) {
    left_ = 4;
    state_ = State::kMask;
    return;
  }
  payload_left_ = length_;
  state_ = length_ > 0 ? State::kPayload : State::kFirst;
}

size_t EncodeFrameHeader(bool binary, uint64_t length, unsigned char* out) {
  out[0] = static_cast<unsigned char>(0x80u | (binary ? 0x2u : 0x1u));  // FIN + opcode
  if (length < 126) {
    out[1] = static_cast<unsigned char>(length);
    return 2;
  }
  if (length <= 0xFFFF) {
    out[1] = 126;
    out[2] = static_cast<unsigned char>(length >> 8);
    out[3] = static_cast<unsigned char>(length & 0xFFu);
    return 4;
  }
  out[1] = 127;
  for (int i = 0; i < 8; ++i) out[2 + i] = static_cast<unsigned char>(length >> (56 - 8 * i));
  return kMaxFrameHeader;
}

bool WsFrameScanner::PopWasText() {
  if (was_text_.empty()) return false;
  const bool text = was_text_.front();
  was_text_.pop_front();
  return text;
}

}  // namespace teleop::server::net
