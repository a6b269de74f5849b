#include "server/app/grasp_monitor.h"

#include <chrono>

namespace teleop::server::app {
namespace {

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

GraspMonitor::GraspMonitor(std::shared_ptr<const grasp::HandCollision> hand,
                           const urdf::HandModel& model)
    : hand_(std::move(hand)), model_(&model) {}

GraspMonitor::~GraspMonitor() = default;
GraspMonitor::GraspMonitor(GraspMonitor&&) noexcept = default;

void GraspMonitor::SetAsynchronous(bool asynchronous) {
  if (asynchronous && !worker_) worker_ = std::make_unique<GraspQualityWorker>();
  if (!asynchronous) worker_.reset();
}

grasp::GraspQuality ObjectQuality(const grasp::Object& object,
                                  const std::vector<grasp::HandContact>& contacts, int index) {
  grasp::QualityOptions options;
  options.center_m = object.palm_from_object.translation();
  options.torque_scale_m = grasp::CharacteristicLength(object);
  // Contacts within kMergeDistance of one another (a fingertip ball and its distal link on
  // the same spot) are one contact, the deepest: near-duplicate friction cones add no
  // quality and make the 6D hull many times slower.
  constexpr double kMergeDistance = 0.005;
  std::vector<const grasp::HandContact*> kept;
  for (const grasp::HandContact& c : contacts) {
    if (c.object != index) continue;
    bool merged = false;
    for (const grasp::HandContact*& k : kept) {
      if ((k->point_m - c.point_m).norm() >= kMergeDistance) continue;
      if (c.depth_m > k->depth_m) k = &c;
      merged = true;
      break;
    }
    if (!merged) kept.push_back(&c);
  }
  std::vector<grasp::Contact> on_object;
  for (const grasp::HandContact* c : kept)
    on_object.push_back({c->point_m, c->normal, object.friction});
  return grasp::GraspQualityMeasure(options).Evaluate(on_object);
}

GraspState GraspMonitor::Evaluate(const std::shared_ptr<const mapping::SceneGeometry>& geometry,
                                  const Eigen::VectorXd& positions) {
  GraspState state;
  if (!hand_ || !geometry || geometry->objects.empty()) return state;
  const auto t0 = std::chrono::steady_clock::now();
  state.active = true;
  if (geometry != built_for_) {
    finder_.emplace(hand_, geometry->objects, geometry->contact_margin_m);
    built_for_ = geometry;
  }
  state.contacts = finder_->Find(model_->LinkPosesInRoot(model_->FullPositions(positions)));
  for (const grasp::HandContact& c : state.contacts)
    state.contact_links.push_back(model_->links()[static_cast<size_t>(c.link)].name);
  ++sequence_;
  for (size_t o = 0; o < geometry->objects.size(); ++o) {
    int count = 0;
    for (const grasp::HandContact& c : state.contacts) count += c.object == static_cast<int>(o);
    state.contacts_per_object.push_back(count);
    if (!worker_)
      state.quality.push_back(
          ObjectQuality(geometry->objects[o], state.contacts, static_cast<int>(o)));
  }
  if (worker_) {
    worker_->Submit(sequence_, geometry, state.contacts);
    const auto latest = worker_->Latest();
    if (latest && latest->geometry == geometry) {
      state.quality = latest->quality;
      state.quality_age = sequence_ - latest->sequence;
      state.quality_latency_us = latest->latency_us;
    } else {
      state.quality.assign(geometry->objects.size(), grasp::GraspQuality{});
    }
  }
  state.us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return state;
}

nlohmann::json GraspStateJson(const GraspState& state, const std::vector<std::string>& finger_names,
                              const std::vector<double>& squeeze_m) {
  nlohmann::json contacts = nlohmann::json::array();
  for (size_t i = 0; i < state.contacts.size(); ++i) {
    const grasp::HandContact& c = state.contacts[i];
    contacts.push_back({{"link", state.contact_links[i]},
                        {"object", c.object},
                        {"point_m", Vec(c.point_m)},
                        {"normal", Vec(c.normal)},
                        {"depth_m", c.depth_m}});
  }
  nlohmann::json squeeze = nlohmann::json::object();
  for (size_t i = 0; i < finger_names.size() && i < squeeze_m.size(); ++i)
    squeeze[finger_names[i]] = squeeze_m[i];
  nlohmann::json quality = nlohmann::json::array();
  for (size_t o = 0; o < state.quality.size(); ++o) {
    const grasp::GraspQuality& q = state.quality[o];
    quality.push_back({{"object", o},
                       {"contacts", state.contacts_per_object[o]},
                       {"force_closure", q.force_closure},
                       {"epsilon", q.epsilon},
                       {"volume", q.volume}});
  }
  return {{"contacts", contacts},
          {"squeeze_m", squeeze},
          {"quality", quality},
          {"grasp_us", state.us},
          {"quality_age", state.quality_age},
          {"quality_latency_us", state.quality_latency_us}};
}

}  // namespace teleop::server::app
