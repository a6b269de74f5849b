#include "server/hub.h"

#include <algorithm>

#include "server/websocket_session.h"

namespace teleop::server {

const std::vector<std::string>& Hub::Topics() {
  static const std::vector<std::string> kTopics = {"/hand/joint_states", "/vision/markers", "/status",
                                                   "/scene",             "/stats",          "/camera/left",
                                                   "/camera/right",      "/calibration/board"};
  return kTopics;
}

bool Hub::IsTopic(const std::string& topic) {
  const auto& topics = Topics();
  return std::find(topics.begin(), topics.end(), topic) != topics.end();
}

const std::vector<std::string>& Hub::DefaultTopics() {
  static const std::vector<std::string> kDefault(Topics().begin(), Topics().begin() + 5);
  return kDefault;
}

void Hub::Publish(const std::string& topic, const nlohmann::json& msg, int64_t stamp_ns) {
  std::string text = R"({"op":"publish","topic":)";
  text += nlohmann::json(topic).dump();
  text += R"(,"stamp_ns":)";
  text += std::to_string(stamp_ns);
  text += R"(,"msg":)";
  text += msg.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  text += '}';
  PublishBuffer(topic, std::make_shared<const std::string>(std::move(text)), false);
}

void Hub::PublishImage(const std::string& camera, const std::string& jpeg, int64_t stamp_ns) {
  const std::string topic = "/camera/" + camera;
  if (!HasSubscribers(topic)) return;
  std::string frame = nlohmann::json{{"topic", topic}, {"camera", camera}, {"stamp_ns", stamp_ns}, {"format", "jpeg"}}
                          .dump();
  frame += '\n';
  frame += jpeg;
  PublishBuffer(topic, std::make_shared<const std::string>(std::move(frame)), true);
}

void Hub::PublishBuffer(const std::string& topic, std::shared_ptr<const std::string> buffer, bool binary) {
  published_total_.fetch_add(1, std::memory_order_relaxed);
  for (const auto& session : Sessions()) session->Enqueue(topic, buffer, binary);
}

void Hub::Join(const std::shared_ptr<WebsocketSession>& session) {
  std::lock_guard lock(mutex_);
  sessions_.push_back(session);
}

void Hub::Leave(const WebsocketSession* session) {
  std::lock_guard lock(mutex_);
  std::erase_if(sessions_, [session](const std::weak_ptr<WebsocketSession>& weak) {
    const auto strong = weak.lock();
    return !strong || strong.get() == session;
  });
}

std::vector<std::shared_ptr<WebsocketSession>> Hub::Sessions() const {
  std::vector<std::shared_ptr<WebsocketSession>> out;
  std::lock_guard lock(mutex_);
  out.reserve(sessions_.size());
  for (const auto& weak : sessions_) {
    if (auto strong = weak.lock()) out.push_back(std::move(strong));
  }
  return out;
}

bool Hub::HasSubscribers(const std::string& topic) const {
  for (const auto& session : Sessions()) {
    if (session->Subscribed(topic)) return true;
  }
  return false;
}

size_t Hub::ClientCount() const { return Sessions().size(); }

nlohmann::json Hub::Stats() const {
  nlohmann::json clients = nlohmann::json::array();
  size_t max_queue = 0;
  for (const auto& session : Sessions()) {
    nlohmann::json one = session->Stats();
    max_queue = std::max(max_queue, one["queued"].get<size_t>());
    clients.push_back(std::move(one));
  }
  return {{"clients", clients.size()},
          {"published", published_total_.load()},
          {"sent", sent_total_.load()},
          {"drops", drops_total_.load()},
          {"max_queue", max_queue},
          {"per_client", std::move(clients)}};
}

}  // namespace teleop::server
