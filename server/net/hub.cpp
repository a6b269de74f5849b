#include "server/net/hub.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "common/steady_clock.h"
#include "server/api/services.h"
#include "server/net/websocket_session.h"

namespace teleop::server::net {

const std::vector<std::string>& Hub::Topics() {
  static const std::vector<std::string> kTopics = [] {
    std::vector<std::string> names;
    for (const auto& topic : server::Topics()) names.push_back(topic.name);
    return names;
  }();
  return kTopics;
}

bool Hub::IsTopic(const std::string& topic) { return TopicIndex(topic) >= 0; }

int Hub::TopicIndex(const std::string& topic) {
  const auto& topics = Topics();
  const auto it = std::find(topics.begin(), topics.end(), topic);
  return it == topics.end() ? -1 : static_cast<int>(it - topics.begin());
}

namespace {

// This thread's innermost Hub::FrameBatch, if any.
thread_local Hub::FrameBatch* batching = nullptr;

}  // namespace

Hub::FrameBatch::FrameBatch(Hub& hub) : hub_(hub), outer_(batching) { batching = this; }

Hub::FrameBatch::~FrameBatch() {
  batching = outer_;
  if (outer_ != nullptr && &outer_->hub_ == &hub_) {  // the outer one sends them
    outer_->held_.insert(outer_->held_.end(), std::make_move_iterator(held_.begin()),
                         std::make_move_iterator(held_.end()));
    return;
  }
  std::shared_lock fanout(hub_.fanout_mutex_);
  for (const auto& session : hub_.Sessions()) session->Deliver(held_);
}

namespace {

// A ROS message's header stamp {sec, nanosec} (of its first transform or marker for
// TFMessage and MarkerArray) on the Unix epoch, else the wall clock now.
int64_t EpochStampNs(const nlohmann::json& msg) {
  const nlohmann::json* header = nullptr;
  if (msg.is_object()) {
    for (const char* list : {"transforms", "markers"}) {
      const auto it = msg.find(list);
      if (it != msg.end() && it->is_array() && !it->empty() && (*it)[0].is_object() &&
          (*it)[0].contains("header"))
        header = &(*it)[0]["header"];
    }
    if (msg.contains("header")) header = &msg["header"];
  }
  if (header != nullptr && header->is_object() && header->contains("stamp")) {
    const nlohmann::json& stamp = (*header)["stamp"];
    if (stamp.is_object() && stamp.value("sec", nlohmann::json()).is_number_integer() &&
        stamp.value("nanosec", nlohmann::json()).is_number_integer()) {
      return stamp["sec"].get<int64_t>() * 1000000000 + stamp["nanosec"].get<int64_t>();
    }
  }
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void Hub::Publish(const std::string& topic, const nlohmann::json& msg, int64_t stamp_ns) {
  const int64_t published_ns = common::SteadyNowNs();
  std::string text = R"({"op":"publish","topic":)";
  text += nlohmann::json(topic).dump();
  text += R"(,"stamp_ns":)";
  text += std::to_string(stamp_ns);
  text += R"(,"msg":)";
  const auto msg_offset = static_cast<uint32_t>(text.size());
  text += msg.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  text += '}';
  Fan(topic, std::make_shared<const std::string>(std::move(text)), false, published_ns, msg_offset,
      EpochStampNs(msg));
}

void Hub::PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) {
  const FrameBatch batch(*this);
  for (const auto& message : messages) Publish(message.topic, message.msg, stamp_ns);
}

void Hub::PublishImage(const std::string& camera, const std::string& jpeg, int64_t stamp_ns) {
  const std::string topic = "/camera/" + camera;
  const TopicSpec* spec = FindTopic(topic);
  if (spec == nullptr || !spec->binary || !HasSubscribers(topic)) return;
  std::string frame = nlohmann::json{
      {"topic", topic},
      {"camera", camera},
      {"stamp_ns", stamp_ns},
      {"format", "jpeg"}}.dump();
  frame += '\n';
  frame += jpeg;
  PublishBuffer(topic, std::make_shared<const std::string>(std::move(frame)), spec->binary);
}

void Hub::PublishBuffer(const std::string& topic, std::shared_ptr<const std::string> buffer,
                        bool binary, int64_t published_ns) {
  Fan(topic, std::move(buffer), binary, published_ns, 0, 0);
}

void Hub::Fan(const std::string& topic, std::shared_ptr<const std::string> buffer, bool binary,
              int64_t published_ns, uint32_t msg_offset, int64_t epoch_ns) {
  published_total_.fetch_add(1, std::memory_order_relaxed);
  const int index = TopicIndex(topic);
  if (index < 0) return;
  PublishedMessage message{static_cast<size_t>(index),
                           std::move(buffer),
                           binary,
                           published_ns != 0 ? published_ns : common::SteadyNowNs(),
                           msg_offset,
                           epoch_ns};
  if (batching != nullptr && &batching->hub_ == this) {
    batching->held_.push_back(std::move(message));
    return;
  }
  std::shared_lock fanout(fanout_mutex_);
  for (const auto& session : Sessions()) session->Deliver({&message, 1});
}

size_t Hub::CloseStalledWriters(std::chrono::nanoseconds limit) {
  std::shared_lock fanout(fanout_mutex_);
  const int64_t now = common::SteadyNowNs();
  size_t closed = 0;
  for (const auto& session : Sessions())
    closed += session->CloseIfStalled(now, limit.count()) ? 1 : 0;
  return closed;
}

void Hub::Join(const std::shared_ptr<WebsocketSession>& session) {
  std::lock_guard lock(mutex_);
  sessions_.push_back({session.get(), session});
}

void Hub::DetachAll() {
  std::unique_lock fanout(fanout_mutex_);
  std::lock_guard lock(mutex_);
  sessions_.clear();
}

void Hub::Leave(const WebsocketSession* session) {
  std::lock_guard lock(mutex_);
  std::erase_if(sessions_, [session](const Joined& joined) {
    return joined.session == session || joined.weak.expired();
  });
}

std::vector<std::shared_ptr<WebsocketSession>> Hub::Sessions() const {
  std::vector<std::shared_ptr<WebsocketSession>> out;
  std::lock_guard lock(mutex_);
  out.reserve(sessions_.size());
  for (const auto& joined : sessions_) {
    if (auto strong = joined.weak.lock()) out.push_back(std::move(strong));
  }
  return out;
}

bool Hub::HasSubscribers(const std::string& topic) const {
  std::shared_lock fanout(fanout_mutex_);
  for (const auto& session : Sessions()) {
    if (session->Subscribed(topic)) return true;
  }
  return false;
}

size_t Hub::ClientCount() const {
  std::shared_lock fanout(fanout_mutex_);
  return Sessions().size();
}

nlohmann::json Hub::Stats() const {
  std::shared_lock fanout(fanout_mutex_);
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
          {"write_timeouts", write_timeouts_total_.load()},
          {"max_queue", max_queue},
          {"per_client", std::move(clients)}};
}

}  // namespace teleop::server::net
