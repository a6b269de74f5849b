// The schemas of server/api/services.h hold for the real TeleopSystem: every service's 200
// answer matches its response schema, every published JSON topic its topic schema.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "server/api/publisher.h"
#include "server/api/services.h"
#include "server/app/teleop_system.h"

namespace teleop::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Keeps the last message of each topic; every topic has a subscriber.
class RecordingPublisher : public Publisher {
 public:
  void Publish(const std::string& topic, const json& msg, int64_t) override {
    std::lock_guard lock(mutex_);
    last_[topic] = msg;
  }
  void PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) override {
    for (const auto& message : messages) Publish(message.topic, message.msg, stamp_ns);
  }
  void PublishImage(const std::string&, const std::string&, int64_t) override {}
  bool HasSubscribers(const std::string&) const override { return true; }
  json NetworkStats() const override { return {{"clients", 0}, {"per_client", json::array()}}; }
  std::map<std::string, json> Last() const {
    std::lock_guard lock(mutex_);
    return last_;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, json> last_;
};

class ServiceSchemas : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("teleop_schemas_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    app::SystemOptions options;
    options.source = "synthetic:pinch@640x480";
    options.call_timeout = std::chrono::seconds(20);
    options.grasps_dir = (dir_ / "grasps").string();
    system_ = std::make_unique<app::TeleopSystem>(options, publisher_);
    system_->Start();
  }
  void TearDown() override {
    system_->Stop();
    fs::remove_all(dir_);
  }
  /// Calls `name` and checks a 200 answer against the table's response schema.
  ServiceResult Checked(const std::string& name, const json& args = json::object()) {
    const ServiceSpec* spec = FindService(name);
    EXPECT_NE(spec, nullptr) << name;
    if (spec == nullptr) return {};
    EXPECT_EQ(SchemaViolation(spec->request_schema, args), "") << name;
    const ServiceResult result = system_->Call(name, args);
    if (result.status == 200) {
      EXPECT_EQ(SchemaViolation(spec->response_schema, result.body), "")
          << name << ": " << result.body.dump().substr(0, 300);
      checked_.insert(name);
    }
    return result;
  }

  fs::path dir_;
  RecordingPublisher publisher_;
  std::unique_ptr<app::TeleopSystem> system_;
  std::set<std::string> checked_;
};

TEST_F(ServiceSchemas, AnswersAndTopicsMatchTheTables) {
  // Wait for frames (and the auto-initialization on the known synthetic calibration).
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end &&
         !system_->Call("state.get", json::object()).body["status"].value("initialized", false))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The network's own services (lease, audit, sessions) are not the system's: tests/net.
  for (const auto& spec : Services()) {
    if (spec.role == Role::kObserver && !spec.network && !spec.name.starts_with("grasps.")) {
      EXPECT_EQ(Checked(spec.name).status, 200) << spec.name;
    }
  }
  const json calibration = system_->Call("calibration.get", json::object()).body;
  ASSERT_TRUE(calibration.contains("yaml"));
  EXPECT_EQ(Checked("calibration.put", {{"yaml", calibration["yaml"]}}).status, 200);
  EXPECT_EQ(Checked("calibration.capture").status, 200);
  EXPECT_EQ(Checked("calibration.solve").status, 409);  // too few pairs: no 200 to check
  EXPECT_EQ(Checked("calibration.save", {{"path", (dir_ / "stereo.yml").string()}}).status, 200);
  EXPECT_EQ(Checked("config.put", {{"filter", json::object()}}).status, 200);
  EXPECT_EQ(Checked("config.save", {{"path", (dir_ / "config.json").string()}}).status, 200);
  EXPECT_EQ(Checked("mapping.put", {{"fingers", {{"index", {{"k", 1.1}}}}}}).status, 200);
  EXPECT_EQ(Checked("clutch", {{"engaged", true}}).status, 200);
  EXPECT_EQ(Checked("clutch", {{"engaged", false}}).status, 200);
  EXPECT_EQ(Checked("estop").status, 200);
  EXPECT_EQ(Checked("resume").status, 200);
  EXPECT_EQ(Checked("init").status, 200);
  EXPECT_EQ(Checked("record.start", {{"dir", (dir_ / "rec").string()}}).status, 200);
  EXPECT_EQ(Checked("record.stop").status, 200);
  EXPECT_EQ(Checked("source.put", {{"source", "synthetic:idle@640x480"}}).status, 200);
  EXPECT_EQ(Checked("grasps.save", {{"name", "ball"}}).status, 409);  // no object yet
  EXPECT_EQ(Checked("config.put", {{"scene", {{"objects", {{{"shape", "sphere"}}}}}}}).status, 200);
  const ServiceResult saved = Checked("grasps.save", {{"name", "ball"}});
  EXPECT_EQ(saved.status, 200);
  EXPECT_TRUE(saved.body["k"].contains("index")) << saved.body["k"].dump();  // the mapping's k_i
  EXPECT_TRUE(fs::exists(dir_ / "grasps" / "ball.json"));
  EXPECT_EQ(Checked("grasps.list").body["grasps"].size(), 1u);
  EXPECT_EQ(Checked("grasps.get", {{"id", "ball"}}).status, 200);
  EXPECT_EQ(Checked("grasps.get", {{"id", "../ball"}}).body["error"]["code"], "bad_id");
  EXPECT_EQ(Checked("grasps.trajectory", {{"id", "ball"}}).status, 200);
  EXPECT_EQ(Checked("grasps.execute", {{"id", "ball"}}).status, 200);
  EXPECT_EQ(Checked("grasps.cancel").status, 200);
  EXPECT_EQ(Checked("grasps.execute", {{"id", "nothing"}}).status, 404);
  EXPECT_EQ(Checked("grasps.delete", {{"id", "ball"}}).status, 200);
  EXPECT_EQ(Checked("grasps.get", {{"id", "ball"}}).status, 404);
  EXPECT_EQ(Checked("grasps.save", {{"name", ""}}).body["error"]["code"], "bad_name");
  std::set<std::string> all;
  for (const auto& spec : Services())
    if (!spec.network) all.insert(spec.name);
  all.erase("calibration.solve");
  EXPECT_EQ(checked_, all);

  const auto stats_by = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < stats_by && !publisher_.Last().contains("/stats"))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // published once a second
  std::set<std::string> seen;
  for (const auto& [topic, msg] : publisher_.Last()) {
    const TopicSpec* spec = FindTopic(topic);
    ASSERT_NE(spec, nullptr) << topic;
    EXPECT_EQ(SchemaViolation(spec->schema, msg), "") << topic << ": " << msg.dump().substr(0, 300);
    seen.insert(topic);
  }
  for (const auto& topic : Topics()) {
    if (topic.periodic) {
      EXPECT_TRUE(seen.contains(topic.name)) << topic.name;
    }
  }
}

}  // namespace
}  // namespace teleop::server
