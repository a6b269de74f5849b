#include "server/app/command_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>

namespace teleop::server::app {
namespace {

using namespace std::chrono_literals;

/// Runs the queue's commands on a thread of its own, as the pipeline thread does.
class Loop {
 public:
  Loop(CommandQueue& queue, CommandQueue::Executor execute)
      : thread_([&queue, execute] {
          while (!queue.closed()) {
            queue.WaitUntil(CommandQueue::Clock::now() + 50ms);
            queue.RunPending(execute);
          }
        }) {}
  ~Loop() { thread_.join(); }

 private:
  std::thread thread_;
};

TEST(CommandQueue, RefusesCallsBeforeItOpens) {
  CommandQueue queue;
  const ServiceResult result = queue.Call("state.get", {}, 100ms);
  EXPECT_EQ(result.status, 503);
  EXPECT_EQ(result.body["error"]["code"], "not_running");
}

TEST(CommandQueue, RunsCallsOnTheLoopThreadAndAnswersThem) {
  CommandQueue queue;
  queue.Open();
  std::atomic<std::thread::id> ran_on{};
  {
    Loop loop(queue, [&](const std::string& name, const nlohmann::json& args) {
      ran_on = std::this_thread::get_id();
      return ServiceResult::Ok({{"name", name}, {"args", args}});
    });
    const ServiceResult result = queue.Call("mapping.put", {{"k", 1}}, 5s);
    EXPECT_EQ(result.status, 200);
    EXPECT_EQ(result.body["name"], "mapping.put");
    EXPECT_EQ(result.body["args"]["k"], 1);
    EXPECT_NE(ran_on.load(), std::this_thread::get_id());
    queue.Close();
  }
}

TEST(CommandQueue, AnExceptionOfAHandlerIsAnInternalError) {
  CommandQueue queue;
  queue.Open();
  Loop loop(queue, [](const std::string&, const nlohmann::json&) -> ServiceResult {
    throw std::runtime_error("handler broke");
  });
  const ServiceResult result = queue.Call("init", {}, 5s);
  EXPECT_EQ(result.status, 500);
  EXPECT_EQ(result.body["error"]["code"], "internal");
  EXPECT_EQ(result.body["error"]["message"], "handler broke");
  queue.Close();
}

TEST(CommandQueue, ALoopThatDoesNotAnswerInTimeGivesBusy) {
  CommandQueue queue;
  queue.Open();
  const ServiceResult result = queue.Call("init", {}, 20ms);  // nobody runs the queue
  EXPECT_EQ(result.status, 503);
  EXPECT_EQ(result.body["error"]["code"], "busy");
}

TEST(CommandQueue, CloseAnswersWhatIsQueuedAndRefusesTheRest) {
  CommandQueue queue;
  queue.Open();
  ServiceResult queued;
  std::thread caller([&] { queued = queue.Call("init", {}, 10s); });
  // The call is queued once WaitUntil returns early for it.
  queue.WaitUntil(CommandQueue::Clock::now() + 10s);
  queue.Close();
  caller.join();
  EXPECT_EQ(queued.status, 503);
  EXPECT_EQ(queued.body["error"]["code"], "stopping");
  EXPECT_EQ(queue.Call("init", {}, 10ms).body["error"]["code"], "not_running");
}

}  // namespace
}  // namespace teleop::server::app
