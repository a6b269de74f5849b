#include "mapping/ik_chain.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <string>

namespace teleop::mapping {

namespace {

/// A joint position expressed as multiplier * independent[variable] + offset
/// (variable -1: the position is the constant `offset`).
struct Resolved {
  int variable = -1;
  double multiplier = 1.0;
  double offset = 0.0;
};

Resolved Resolve(const urdf::HandModel& model, int joint_index) {
  Resolved resolved;
  const auto& joints = model.joints();
  for (size_t depth = 0; depth <= joints.size(); ++depth) {
    const urdf::Joint& joint = joints.at(static_cast<size_t>(joint_index));
    if (joint.type == urdf::JointType::kFixed) return {-1, 1.0, resolved.offset};
    if (joint.independent_index >= 0) {
      resolved.variable = joint.independent_index;
      return resolved;
    }
    if (!joint.mimic || joint.mimic->source < 0) return {-1, 1.0, resolved.offset};
    // position = m * (m_src * x + o_src) + o: compose outer rule with the source's rule.
    resolved.offset += resolved.multiplier * joint.mimic->offset;
    resolved.multiplier *= joint.mimic->multiplier;
    joint_index = joint.mimic->source;
  }
  throw std::invalid_argument("IK: cyclic mimic rule at joint '" +
                              joints.at(static_cast<size_t>(joint_index)).name + "'");
}

Eigen::Isometry3d Motion(const urdf::Joint& joint, double position) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  if (joint.type == urdf::JointType::kPrismatic) {
    motion.translation() = joint.axis * position;
  } else if (joint.type != urdf::JointType::kFixed) {
    motion.linear() = Eigen::AngleAxisd(position, joint.axis).toRotationMatrix();
  }
  return motion;
}

}  // namespace

FingerChain::FingerChain(const urdf::HandModel& model, int finger) {
  if (finger < 0 || finger >= static_cast<int>(model.fingers().size())) {
    throw std::invalid_argument("IK: finger index " + std::to_string(finger) + " out of range");
  }
  const urdf::Finger& spec = model.fingers()[static_cast<size_t>(finger)];
  std::vector<Resolved> resolved;
  for (int joint_index : spec.chain) {
    const Resolved r = Resolve(model, joint_index);
    resolved.push_back(r);
    if (r.variable >= 0) variables_.push_back(r.variable);
  }
  std::sort(variables_.begin(), variables_.end());
  variables_.erase(std::unique(variables_.begin(), variables_.end()), variables_.end());
  if (size() > kMaxFingerVariables) {
    throw std::invalid_argument("IK: finger '" + spec.name + "' has " + std::to_string(size()) +
                                " variables, at most " + std::to_string(kMaxFingerVariables) +
                                " are supported");
  }
  lower_.resize(size());
  upper_.resize(size());
  for (int k = 0; k < size(); ++k) {
    // The mimic followers' limits are part of the leader's bounds.
    const urdf::IndependentBounds& bounds =
        model.independent_bounds().at(static_cast<size_t>(variables_[k]));
    lower_[k] = bounds.lower;
    upper_[k] = bounds.upper;
  }

  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < spec.chain.size(); ++i) {
    const urdf::Joint& joint = model.joints().at(static_cast<size_t>(spec.chain[i]));
    pending = pending * joint.parent_from_joint;
    if (resolved[i].variable < 0) {
      pending = pending * Motion(joint, resolved[i].offset);
      continue;
    }
    if (!(joint.axis.norm() > 1e-12)) {
      throw std::invalid_argument("IK: joint '" + joint.name + "' has a zero axis");
    }
    Moving moving;
    moving.rotation = pending.linear();
    moving.translation = pending.translation();
    moving.axis = joint.axis.normalized();
    moving.prismatic = joint.type == urdf::JointType::kPrismatic;
    moving.variable = static_cast<int>(
        std::lower_bound(variables_.begin(), variables_.end(), resolved[i].variable) -
        variables_.begin());
    moving.multiplier = resolved[i].multiplier;
    moving.offset = resolved[i].offset;
    moving_.push_back(moving);
    pending = Eigen::Isometry3d::Identity();
  }
  tip_in_last_ = pending * spec.tip_offset;
}

Eigen::Vector3d FingerChain::Tip(const FingerVector& q, FingerJacobian* jacobian) const {
  // The revolute column of variable v is sum_j m_j a_j x (tip - p_j)
  // = (sum_j m_j a_j) x tip - sum_j m_j (a_j x p_j): accumulate both sums in one pass.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxFingerVariables> axis_sum, moment_sum;
  if (jacobian != nullptr) {
    axis_sum.setZero(3, size());
    moment_sum.setZero(3, size());
    jacobian->setZero(3, size());
  }
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const Moving& m : moving_) {
    origin += rotation * m.translation;
    rotation = rotation * m.rotation;
    const Eigen::Vector3d axis = rotation * m.axis;
    const double position = m.multiplier * q[m.variable] + m.offset;
    if (m.prismatic) {
      if (jacobian != nullptr) jacobian->col(m.variable) += m.multiplier * axis;
      origin += axis * position;
    } else {
      if (jacobian != nullptr) {
        axis_sum.col(m.variable) += m.multiplier * axis;
        moment_sum.col(m.variable) += m.multiplier * axis.cross(origin);
      }
      rotation = rotation * Eigen::AngleAxisd(position, m.axis).toRotationMatrix();
    }
  }
  const Eigen::Vector3d tip = origin + rotation * tip_in_last_;
  if (jacobian != nullptr) {
    for (int v = 0; v < size(); ++v) {
      jacobian->col(v) += axis_sum.col(v).cross(tip) - moment_sum.col(v);
    }
  }
  return tip;
}

}  // namespace teleop::mapping
