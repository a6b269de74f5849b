#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "server/api/controller.h"

namespace teleop::server::app {

/// Service calls from network threads, run on the pipeline thread: Call() queues a
/// command and waits for its result (503 "busy" after the timeout), the pipeline thread
/// runs what is queued between frames, so the frame loop needs no locks and the network
/// never blocks it. The queue also paces the loop: WaitUntil sleeps until a deadline, a
/// command or Close().
class CommandQueue {
 public:
  using Clock = std::chrono::steady_clock;
  using Executor =
      std::function<ServiceResult(const std::string& name, const nlohmann::json& args)>;

  /// Accepts commands from now on (until Close()).
  void Open();
  /// Refuses new commands and wakes the loop; queued ones are answered 503 "stopping".
  void Close();
  /// Whether Close() was called since the last Open().
  bool closed() const;

  /// Queues `name` and waits up to `timeout` for the pipeline thread's result (any thread).
  ServiceResult Call(const std::string& name, const nlohmann::json& args,
                     std::chrono::milliseconds timeout);
  /// Runs every queued command with `execute` (pipeline thread); an exception becomes
  /// 500 "internal".
  void RunPending(const Executor& execute);
  /// Sleeps until `deadline`, a queued command or Close(), whichever comes first.
  void WaitUntil(Clock::time_point deadline);

 private:
  struct Command {
    std::string name;
    nlohmann::json args;
    std::promise<ServiceResult> promise;
  };

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Command>> commands_;
  bool open_ = false;
  bool closed_ = false;
};

}  // namespace teleop::server::app
