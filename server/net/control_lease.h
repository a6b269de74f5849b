#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace teleop::server::net {

/// One operator in control at a time (DESIGN.md §8). The lease belongs to one client id
/// ("ws:12" for a WebSocket connection, "rest:ID" for a script's named lease); it ends when
/// the holder releases it, its connection drops (Release), or nothing is heard from it for
/// `timeout` (Touch is the heartbeat). Another operator may ask to take over: the holder
/// grants it, or it happens when the holder times out. E-stop never needs the lease.
/// Thread-safe; stamps are steady-clock ns.
class ControlLease {
 public:
  /// A lease that lapses after `timeout` without a heartbeat.
  explicit ControlLease(std::chrono::milliseconds timeout) : timeout_(timeout) {}

  /// Takes the lease for `id` (shown as `label`, e.g. "operator 127.0.0.1:5312") if no one
  /// holds it, the holder timed out, or `id` holds it already (then only a heartbeat).
  /// Returns whether `id` holds it now.
  bool Acquire(const std::string& id, const std::string& label, int64_t now_ns);
  /// Whether `id` holds the lease now; if it does, counts as its heartbeat.
  bool Touch(const std::string& id, int64_t now_ns);
  /// Gives the lease up if `id` holds it (to the client that asked to take over, if one
  /// did); forgets a takeover `id` asked for. Returns whether `id` held it.
  bool Release(const std::string& id, int64_t now_ns);
  /// `id` asks for the lease: granted at once if free or lapsed, else the holder is asked
  /// (State() shows the request). Returns whether `id` holds it now.
  bool RequestTakeover(const std::string& id, const std::string& label, int64_t now_ns);
  /// The holder `id` hands the lease to the client that asked for it; returns whether
  /// there was one to hand it to.
  bool Grant(const std::string& id, int64_t now_ns);
  /// The holder's label, or nullopt if no one holds it (a lapsed lease is free).
  std::optional<std::string> HolderLabel(int64_t now_ns) const;
  /// {"held":bool,"holder":LABEL|null,"since_ns","idle_ms","timeout_ms",
  /// "takeover_requested_by":LABEL|null,"you":bool (for `viewer_id`)}.
  nlohmann::json State(int64_t now_ns, const std::string& viewer_id = "") const;

 private:
  struct Client {
    std::string id;
    std::string label;
  };
  bool HeldLocked(int64_t now_ns) const;
  void TakeLocked(const Client& client, int64_t now_ns);

  const std::chrono::milliseconds timeout_;
  mutable std::mutex mutex_;
  std::optional<Client> holder_;
  int64_t since_ns_ = 0;
  int64_t last_seen_ns_ = 0;
  std::optional<Client> requester_;
};

}  // namespace teleop::server::net
