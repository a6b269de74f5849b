#include "server/app/command_queue.h"

namespace teleop::server::app {

void CommandQueue::Open() {
  std::lock_guard lock(mutex_);
  open_ = true;
  closed_ = false;
}

void CommandQueue::Close() {
  std::deque<std::shared_ptr<Command>> left;
  {
    std::lock_guard lock(mutex_);
    open_ = false;
    closed_ = true;
    left.swap(commands_);
  }
  wake_.notify_all();
  for (auto& command : left)
    command->promise.set_value(ServiceResult::Error(503, "stopping", "the server is stopping"));
}

bool CommandQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

ServiceResult CommandQueue::Call(const std::string& name, const nlohmann::json& args,
                                 std::chrono::milliseconds timeout) {
  auto command = std::make_shared<Command>();
  command->name = name;
  command->args = args;
  auto future = command->promise.get_future();
  {
    std::lock_guard lock(mutex_);
    if (!open_) return ServiceResult::Error(503, "not_running", "the pipeline is not running");
    commands_.push_back(command);
  }
  wake_.notify_all();
  if (future.wait_for(timeout) != std::future_status::ready)
    return ServiceResult::Error(503, "busy", "the pipeline did not answer '" + name + "' in time");
  return future.get();
}

void CommandQueue::RunPending(const Executor& execute) {
  std::deque<std::shared_ptr<Command>> batch;
  {
    std::lock_guard lock(mutex_);
    batch.swap(commands_);
  }
  for (auto& command : batch) {
    ServiceResult result;
    try {
      result = execute(command->name, command->args);
    } catch (const std::exception& e) {
      result = ServiceResult::Error(500, "internal", e.what());
    }
    command->promise.set_value(std::move(result));
  }
}

void CommandQueue::WaitUntil(Clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  wake_.wait_until(lock, deadline, [this] { return closed_ || !commands_.empty(); });
}

}  // namespace teleop::server::app
