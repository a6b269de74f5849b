#include "urdf/hand_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::urdf {
namespace {

/// Rotates `v` about the unit axis `k` by `angle` (Rodrigues), without building a matrix.
Eigen::Vector3d RotateAbout(const Eigen::Vector3d& k, double angle, const Eigen::Vector3d& v) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return v * c + k.cross(v) * s + k * (k.dot(v) * (1.0 - c));
}

/// Applies the joint's own motion (in the joint frame) to a point of the child link.
Eigen::Vector3d MovePoint(const Joint& joint, double position, const Eigen::Vector3d& p) {
  switch (joint.type) {
    case JointType::kRevolute:
    case JointType::kContinuous:
      return RotateAbout(joint.axis, position, p);
    case JointType::kPrismatic:
      return p + joint.axis * position;
    case JointType::kFixed:
      break;
  }
  return p;
}

/// The joint's motion as a transform (joint frame -> child link frame).
Eigen::Isometry3d Motion(const Joint& joint, double position) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  switch (joint.type) {
    case JointType::kRevolute:
    case JointType::kContinuous:
      motion.linear() = Eigen::AngleAxisd(position, joint.axis).toRotationMatrix();
      break;
    case JointType::kPrismatic:
      motion.translation() = joint.axis * position;
      break;
    case JointType::kFixed:
      break;
  }
  return motion;
}

/// jacobian = rotation * jacobian, column by column (no temporary matrix on the heap).
void RotateColumns(const Eigen::Matrix3d& rotation, Eigen::Matrix3Xd* jacobian) {
  for (Eigen::Index c = 0; c < jacobian->cols(); ++c) {
    const Eigen::Vector3d rotated = rotation * jacobian->col(c);
    jacobian->col(c) = rotated;
  }
}

void CheckSize(const Eigen::VectorXd& v, std::size_t expected, const char* what) {
  if (static_cast<std::size_t>(v.size()) != expected) {
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(expected) +
                                " positions, got " + std::to_string(v.size()));
  }
}

template <typename T>
int IndexByName(const std::vector<T>& items, const std::string& name) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

std::vector<FingerSpec> HandModel::DefaultFingers() {
  return {{"thumb", "thumb_tip"},
          {"index", "index_tip"},
          {"middle", "middle_tip"},
          {"ring", "ring_tip"}};
}

int HandModel::LinkIndex(const std::string& name) const { return IndexByName(links_, name); }
int HandModel::JointIndex(const std::string& name) const { return IndexByName(joints_, name); }
int HandModel::FingerIndex(const std::string& name) const { return IndexByName(fingers_, name); }

Eigen::VectorXd HandModel::HomePositions() const {
  return Clamp(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(independent_.size())));
}

Eigen::VectorXd HandModel::Clamp(const Eigen::VectorXd& independent) const {
  CheckSize(independent, independent_.size(), "HandModel::Clamp");
  Eigen::VectorXd clamped = independent;
  for (std::size_t i = 0; i < independent_.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    clamped[k] = std::clamp(clamped[k], bounds_[i].lower, bounds_[i].upper);
  }
  return clamped;
}

Eigen::VectorXd HandModel::FullPositions(const Eigen::VectorXd& independent) const {
  Eigen::VectorXd full;
  FullPositionsInto(independent, &full);
  return full;
}

void HandModel::FullPositionsInto(const Eigen::VectorXd& independent, Eigen::VectorXd* full) const {
  CheckSize(independent, independent_.size(), "HandModel::FullPositionsInto");
  const auto n = static_cast<Eigen::Index>(joints_.size());
  if (full->size() != n) full->resize(n);
  full->setZero();
  for (std::size_t i = 0; i < independent_.size(); ++i) {
    (*full)[independent_[i]] = independent[static_cast<Eigen::Index>(i)];
  }
  for (int j : mimic_order_) {
    const Mimic& mimic = *joints_[j].mimic;
    (*full)[j] = mimic.multiplier * (*full)[mimic.source] + mimic.offset;
  }
}

std::vector<Eigen::Isometry3d> HandModel::LinkPosesInRoot(const Eigen::VectorXd& full) const {
  CheckSize(full, joints_.size(), "HandModel::LinkPosesInRoot");
  std::vector<Eigen::Isometry3d> poses(links_.size(), Eigen::Isometry3d::Identity());
  for (int j : joint_order_) {
    const Joint& joint = joints_[j];
    poses[joint.child_link] =
        poses[joint.parent_link] * joint.parent_from_joint * Motion(joint, full[j]);
  }
  return poses;
}

Eigen::Vector3d HandModel::TipInPalm(int finger, const Eigen::VectorXd& full) const {
  CheckSize(full, joints_.size(), "HandModel::TipInPalm");
  const Finger& f = fingers_.at(static_cast<std::size_t>(finger));
  // Walk from the tip back to the root, moving only one point: no matrix products.
  Eigen::Vector3d p = f.tip_offset;
  for (auto it = f.chain.rbegin(); it != f.chain.rend(); ++it) {
    const Joint& joint = joints_[*it];
    p = joint.parent_from_joint * MovePoint(joint, full[*it], p);
  }
  return p;
}

Eigen::Vector3d HandModel::TipJacobian(int finger, const Eigen::VectorXd& full,
                                       Eigen::Matrix3Xd* jacobian) const {
  CheckSize(full, joints_.size(), "HandModel::TipJacobian");
  const Finger& f = fingers_.at(static_cast<std::size_t>(finger));
  const std::vector<ChainColumn>& columns = chain_columns_[static_cast<std::size_t>(finger)];
  const auto cols = static_cast<Eigen::Index>(f.variables.size());
  if (jacobian->cols() != cols) jacobian->resize(3, cols);
  jacobian->setZero();
  // Walk from the tip to the root keeping the tip point and the Jacobian in the current frame.
  Eigen::Vector3d p = f.tip_offset;
  for (std::size_t k = f.chain.size(); k-- > 0;) {
    const Joint& joint = joints_[f.chain[k]];
    const double q = full[f.chain[k]];
    const ChainColumn& column = columns[k];
    if (joint.type == JointType::kRevolute || joint.type == JointType::kContinuous) {
      const Eigen::Matrix3d rotation = Eigen::AngleAxisd(q, joint.axis).toRotationMatrix();
      p = rotation * p;
      RotateColumns(rotation, jacobian);
      if (column.column >= 0) {
        jacobian->col(column.column) += column.multiplier * joint.axis.cross(p);
      }
    } else if (joint.type == JointType::kPrismatic) {
      p += joint.axis * q;
      if (column.column >= 0) jacobian->col(column.column) += column.multiplier * joint.axis;
    }
    p = joint.parent_from_joint * p;
    RotateColumns(joint.parent_from_joint.linear(), jacobian);
  }
  return p;
}

std::vector<int> HandModel::OwnedVariables(int finger) const {
  const Finger& f = fingers_.at(static_cast<std::size_t>(finger));
  std::vector<int> owned;
  for (int v : f.variables) {
    bool shared = false;
    for (std::size_t other = 0; other < fingers_.size(); ++other) {
      if (static_cast<int>(other) == finger) continue;
      const std::vector<int>& vars = fingers_[other].variables;
      shared = shared || std::binary_search(vars.begin(), vars.end(), v);
    }
    if (!shared) owned.push_back(v);
  }
  return owned;
}

double HandModel::FingerLength(int finger) const {
  const Finger& f = fingers_.at(static_cast<std::size_t>(finger));
  const std::vector<Eigen::Isometry3d> poses = LinkPosesInRoot(FullPositions(HomePositions()));
  std::vector<int> owned = OwnedVariables(finger);
  if (owned.empty()) owned = f.variables;  // every joint shared: measure from the first one
  // The variable that moves chain joint j (-1: fixed or none), through mimic rules.
  const auto variable_of = [&](int j) {
    while (joints_[j].mimic) j = joints_[j].mimic->source;
    return joints_[j].type == JointType::kFixed ? -1 : joints_[j].independent_index;
  };
  double length = 0.0;
  bool started = false;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (int j : f.chain) {
    const Joint& joint = joints_[j];
    const int v = variable_of(j);
    // Shared joints (a wrist) and fixed joints before the finger's own first joint do not count.
    if (!started && (v < 0 || !std::binary_search(owned.begin(), owned.end(), v))) continue;
    // The joint frame origin equals the child link origin (the motion keeps it for rotations).
    const Eigen::Vector3d origin =
        (poses[joint.parent_link] * joint.parent_from_joint).translation();
    if (started) length += (origin - previous).norm();
    previous = origin;
    started = true;
  }
  if (started) length += (poses[f.tip_link] * f.tip_offset - previous).norm();
  return length;
}

}  // namespace teleop::urdf
