#pragma once

#include <Eigen/Core>
#include <vector>

#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Largest number of independent variables one finger may have.
inline constexpr int kMaxFingerVariables = 8;

/// Joint positions of one finger (local variable order), no heap allocation.
using FingerVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxFingerVariables, 1>;
/// Positional Jacobian of a fingertip (palm frame) w.r.t. the finger's variables, m/rad or m/m.
using FingerJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxFingerVariables>;

/// A compact kinematic chain from the palm to one fingertip: fixed joints and joints
/// at a constant position are fused into the next moving joint; mimic joints map to
/// their (ultimate) independent source with a composed multiplier and offset.
class FingerChain {
 public:
  /// Builds the chain of finger `finger`. Throws std::invalid_argument if it has more
  /// than kMaxFingerVariables variables or a mimic rule is cyclic.
  FingerChain(const urdf::HandModel& model, int finger);

  /// Number of local variables.
  int size() const { return static_cast<int>(variables_.size()); }
  /// Independent-vector index of each local variable, ascending.
  const std::vector<int>& variables() const { return variables_; }
  /// Position limits of the local variables, mimic followers' limits included
  /// (HandModel::independent_bounds(); continuous joints: +-inf).
  const FingerVector& lower() const { return lower_; }
  const FingerVector& upper() const { return upper_; }

  /// Fingertip position in the palm frame (m) for local positions `q`; when `jacobian`
  /// is not null also writes the analytic geometric positional Jacobian (3 x size()).
  Eigen::Vector3d Tip(const FingerVector& q, FingerJacobian* jacobian) const;

 private:
  struct Moving {
    Eigen::Matrix3d rotation;     ///< previous moving frame (after motion) -> this joint frame
    Eigen::Vector3d translation;  ///< same transform, translation part
    Eigen::Vector3d axis;         ///< unit axis in this joint frame
    bool prismatic = false;
    int variable = 0;  ///< local variable index
    double multiplier = 1.0;
    double offset = 0.0;
  };

  std::vector<Moving> moving_;
  Eigen::Vector3d tip_in_last_ = Eigen::Vector3d::Zero();  ///< tip origin in the last moving frame
  std::vector<int> variables_;
  FingerVector lower_;
  FingerVector upper_;
};

}  // namespace teleop::mapping
