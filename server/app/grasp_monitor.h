#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "grasp/grasp_quality.h"
#include "grasp/hand_collision.h"
#include "mapping/scene.h"
#include "server/app/grasp_quality_worker.h"
#include "urdf/hand_model.h"

namespace teleop::server::app {

/// Contacts and grasp quality of one frame; empty when the scene has no objects.
struct GraspState {
  bool active = false;  ///< the scene has objects (else nothing was computed)
  std::vector<grasp::HandContact> contacts;
  std::vector<std::string> contact_links;    ///< URDF link name of each contact
  std::vector<grasp::GraspQuality> quality;  ///< per scene object
  std::vector<int> contacts_per_object;      ///< contacts on each object
  /// The frame loop's cost, microseconds: contacts + quality, or with the quality on its
  /// worker (GraspMonitor::SetAsynchronous) contacts + the handover.
  double us = 0.0;
  /// Asynchronous quality only: how many Evaluate calls ago the contacts were that `quality`
  /// was computed from (0: this call's), and the worker's latency from handover to result
  /// (microseconds). Before the first result, `quality` is all "no force closure".
  int64_t quality_age = 0;
  double quality_latency_us = 0.0;
};

/// Computes a frame's contacts (FCL, the hand's URDF collision primitives against the scene
/// objects) and each object's grasp quality, only when the scene has objects. Rebuilds its
/// contact finder when the scene geometry changes. Synchronous by default (every state's
/// quality is of its own contacts); SetAsynchronous(true) moves the quality to a worker
/// thread (GraspQualityWorker) and each state carries the latest finished quality. Not
/// thread-safe.
class GraspMonitor {
 public:
  /// `hand` may be null (no collision geometry: nothing is computed).
  GraspMonitor(std::shared_ptr<const grasp::HandCollision> hand, const urdf::HandModel& model);
  ~GraspMonitor();
  GraspMonitor(GraspMonitor&&) noexcept;

  /// Quality on a worker thread (true) or in Evaluate itself (false, the default).
  void SetAsynchronous(bool asynchronous);
  /// The worker when asynchronous, else null (tests and benchmarks wait on it).
  const GraspQualityWorker* worker() const { return worker_.get(); }

  /// State at the independent joint positions `positions` against `geometry`.
  GraspState Evaluate(const std::shared_ptr<const mapping::SceneGeometry>& geometry,
                      const Eigen::VectorXd& positions);
  /// The hand's collision geometry (null if none was loaded).
  const std::shared_ptr<const grasp::HandCollision>& hand() const { return hand_; }

 private:
  std::shared_ptr<const grasp::HandCollision> hand_;
  const urdf::HandModel* model_;
  std::shared_ptr<const mapping::SceneGeometry> built_for_;
  std::optional<grasp::ContactFinder> finder_;
  std::unique_ptr<GraspQualityWorker> worker_;
  int64_t sequence_ = 0;
};

/// The quality of the contacts on object `index` (contacts closer than 5 mm count once, the
/// deepest): wrench space about the object's origin, torques over its characteristic length,
/// its friction at every contact.
grasp::GraspQuality ObjectQuality(const grasp::Object& object,
                                  const std::vector<grasp::HandContact>& contacts, int index);

/// /scene's grasp part: {"contacts":[{"link","object","point_m","normal","depth_m"}],
/// "squeeze_m":{FINGER:m},"quality":[{"object","contacts","force_closure","epsilon","volume"}],
/// "grasp_us" (the frame loop's cost),"quality_age","quality_latency_us"} (GraspState).
nlohmann::json GraspStateJson(const GraspState& state, const std::vector<std::string>& finger_names,
                              const std::vector<double>& squeeze_m);

}  // namespace teleop::server::app
