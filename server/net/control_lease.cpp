#include "server/net/control_lease.h"

namespace teleop::server::net {

bool ControlLease::HeldLocked(int64_t now_ns) const {
  return holder_ && now_ns - last_seen_ns_ <=
                        std::chrono::duration_cast<std::chrono::nanoseconds>(timeout_).count();
}

void ControlLease::TakeLocked(const Client& client, int64_t now_ns) {
  holder_ = client;
  since_ns_ = last_seen_ns_ = now_ns;
  if (requester_ && requester_->id == client.id) requester_.reset();
}

bool ControlLease::Acquire(const std::string& id, const std::string& label, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  if (HeldLocked(now_ns)) {
    if (holder_->id != id) return false;
    last_seen_ns_ = now_ns;
    return true;
  }
  // A lapsed holder's pending takeover goes first.
  if (requester_ && requester_->id != id) {
    TakeLocked(*requester_, now_ns);
    return false;
  }
  TakeLocked({id, label}, now_ns);
  return true;
}

bool ControlLease::Touch(const std::string& id, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  if (!HeldLocked(now_ns) || holder_->id != id) return false;
  last_seen_ns_ = now_ns;
  return true;
}

bool ControlLease::Release(const std::string& id, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  if (requester_ && requester_->id == id) requester_.reset();
  if (!holder_ || holder_->id != id) return false;
  holder_.reset();
  if (requester_) TakeLocked(*requester_, now_ns);  // the one waiting takes it over now
  return true;
}

bool ControlLease::RequestTakeover(const std::string& id, const std::string& label,
                                   int64_t now_ns) {
  std::lock_guard lock(mutex_);
  if (!HeldLocked(now_ns)) {
    TakeLocked({id, label}, now_ns);
    return true;
  }
  if (holder_->id == id) {
    last_seen_ns_ = now_ns;
    return true;
  }
  requester_ = Client{id, label};
  return false;
}

bool ControlLease::Grant(const std::string& id, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  if (!HeldLocked(now_ns) || holder_->id != id || !requester_) return false;
  TakeLocked(*requester_, now_ns);
  return true;
}

std::optional<std::string> ControlLease::HolderLabel(int64_t now_ns) const {
  std::lock_guard lock(mutex_);
  if (!HeldLocked(now_ns)) return std::nullopt;
  return holder_->label;
}

nlohmann::json ControlLease::State(int64_t now_ns, const std::string& viewer_id) const {
  std::lock_guard lock(mutex_);
  const bool held = HeldLocked(now_ns);
  nlohmann::json state = {{"held", held},
                          {"holder", nullptr},
                          {"timeout_ms", timeout_.count()},
                          {"takeover_requested_by", nullptr},
                          {"you", held && !viewer_id.empty() && holder_->id == viewer_id}};
  if (held) {
    state["holder"] = holder_->label;
    state["since_ns"] = since_ns_;
    state["idle_ms"] = (now_ns - last_seen_ns_) / 1000000;
  }
  if (requester_) state["takeover_requested_by"] = requester_->label;
  return state;
}

}  // namespace teleop::server::net
