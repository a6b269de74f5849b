#pragma once

#include <Eigen/Core>
#include <vector>

namespace teleop::grasp {

/// A wrench (force, torque / characteristic length), in the object's frame, dimensionless
/// per unit normal force.
using Wrench = Eigen::Matrix<double, 6, 1>;

/// One point contact with friction between a finger and an object.
struct Contact {
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  ///< contact point, any fixed frame (m)
  /// Unit outward surface normal of the object at the point, same frame; the finger pushes
  /// along -normal.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double friction = 0.5;  ///< Coulomb friction coefficient mu (>= 0)
};

/// Options of the wrench-space measure (Ferrari-Canny, the L1 grasp wrench space).
struct QualityOptions {
  /// Reference point torques are taken about (the object's centre), same frame (m).
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  /// Characteristic length of the object (m): torques are divided by it so that forces and
  /// torques compare (GraspIt! uses the largest radius of the object).
  double torque_scale_m = 0.05;
  int cone_edges = 8;  ///< friction cone linearised to this many edges (>= 3)
};

/// Quality of one grasp.
struct GraspQuality {
  /// True when the origin is strictly inside the wrench hull: the grasp resists any wrench.
  bool force_closure = false;
  /// Radius of the largest ball about the origin inside the hull (0 without force closure).
  double epsilon = 0.0;
  double volume = 0.0;  ///< 6D volume of the wrench hull (0 for a degenerate hull)
  int wrenches = 0;     ///< number of primitive wrenches the hull was built from
};

/// The grasp wrench space measure: contacts in, epsilon / volume / force closure out.
/// Degenerate contact sets (too few, coplanar wrenches, a flat hull) give "no force closure",
/// epsilon 0; they never throw. Thread-safe (each call has its own Qhull state).
class GraspQualityMeasure {
 public:
  /// Throws std::invalid_argument for a non-positive torque scale or fewer than 3 edges.
  explicit GraspQualityMeasure(const QualityOptions& options = {});

  /// The primitive wrenches of the contacts: one per cone edge (one for mu = 0), each with a
  /// unit normal force component. Contacts with a zero normal are skipped.
  std::vector<Wrench> ContactWrenches(const std::vector<Contact>& contacts) const;
  /// Quality of the grasp made by `contacts`. A negative friction counts as 0.
  GraspQuality Evaluate(const std::vector<Contact>& contacts) const;

  const QualityOptions& options() const { return options_; }

 private:
  QualityOptions options_;
};

/// Quality of the convex hull of `wrenches` (Qhull): epsilon is the smallest distance from
/// the origin to a facet when the origin is strictly inside, else 0.
GraspQuality WrenchHullQuality(const std::vector<Wrench>& wrenches);

}  // namespace teleop::grasp
