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
#include "urdf/hand_model.h"

namespace teleop::server::app {

/// Contacts and grasp quality of one frame; empty when the scene has no objects.
struct GraspState {
  bool active = false;  ///< the scene has objects (else nothing was computed)
  std::vector<grasp::HandContact> contacts;
  std::vector<std::string> contact_links;    ///< URDF link name of each contact
  std::vector<grasp::GraspQuality> quality;  ///< per scene object
  std::vector<int> contacts_per_object;      ///< contacts on each object
  double us = 0.0;                           ///< contacts + quality, microseconds
};

/// Computes a frame's contacts (FCL, the hand's URDF collision primitives against the scene
/// objects) and each object's grasp quality, only when the scene has objects. Rebuilds its
/// contact finder when the scene geometry changes. Not thread-safe.
class GraspMonitor {
 public:
  /// `hand` may be null (no collision geometry: nothing is computed).
  GraspMonitor(std::shared_ptr<const grasp::HandCollision> hand, const urdf::HandModel& model);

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
  std::vector<grasp::GraspQualityMeasure> measures_;
};

/// The quality of the contacts on object `index` (contacts closer than 5 mm count once, the
/// deepest): wrench space about the object's origin, torques over its characteristic length,
/// its friction at every contact.
grasp::GraspQuality ObjectQuality(const grasp::Object& object,
                                  const std::vector<grasp::HandContact>& contacts, int index);

/// /scene's grasp part: {"contacts":[{"link","object","point_m","normal","depth_m"}],
/// "squeeze_m":{FINGER:m},"quality":[{"object","contacts","force_closure","epsilon","volume"}]}.
nlohmann::json GraspStateJson(const GraspState& state, const std::vector<std::string>& finger_names,
                              const std::vector<double>& squeeze_m);

}  // namespace teleop::server::app
