#include "mapping/palm_frame.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::mapping {

Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  if (std::abs(std::cos(pitch)) < 1e-9) {
    return {0.0, pitch, std::atan2(-r(0, 1), r(1, 1))};
  }
  return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
}

Eigen::Isometry3d PalmFromBoardPose(const Eigen::Isometry3d& camera_from_board,
                                    const Eigen::Vector3d& origin_in_board_m) {
  Eigen::Isometry3d board_from_palm = Eigen::Isometry3d::Identity();
  board_from_palm.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  board_from_palm.translation() = origin_in_board_m;
  return (camera_from_board * board_from_palm).inverse();
}

void CheckRotation(const Eigen::Matrix3d& rotation, const char* what) {
  if (!rotation.allFinite() ||
      !(rotation.transpose() * rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      std::abs(rotation.determinant() - 1.0) > 1e-6) {
    throw std::invalid_argument(std::string(what) +
                                " must be a rotation matrix (orthonormal, det +1)");
  }
}

namespace {

/// Root-frame position of the first joint finger `f` owns alone (its knuckle), at `poses`.
Eigen::Vector3d Knuckle(const urdf::HandModel& model, int f,
                        const std::vector<Eigen::Isometry3d>& poses) {
  const urdf::Finger& finger = model.fingers()[static_cast<size_t>(f)];
  std::vector<int> owned = model.OwnedVariables(f);
  if (owned.empty()) owned = finger.variables;
  for (int j : finger.chain) {
    int source = j;
    while (model.joints()[source].mimic) source = model.joints()[source].mimic->source;
    const urdf::Joint& joint = model.joints()[j];
    const int v = model.joints()[source].independent_index;
    if (joint.type == urdf::JointType::kFixed || v < 0 ||
        !std::binary_search(owned.begin(), owned.end(), v))
      continue;
    return (poses[joint.parent_link] * joint.parent_from_joint).translation();
  }
  return poses[finger.tip_link] * finger.tip_offset;
}

}  // namespace

Eigen::Matrix3d RobotFromHumanOf(const urdf::HandModel& model, const Eigen::VectorXd& home) {
  const Eigen::VectorXd full = model.FullPositions(home);
  const std::vector<Eigen::Isometry3d> poses = model.LinkPosesInRoot(full);
  const int thumb = model.FingerIndex("thumb");
  Eigen::Vector3d pointing = Eigen::Vector3d::Zero(), knuckles = Eigen::Vector3d::Zero();
  std::vector<int> others;
  for (int f = 0; f < static_cast<int>(model.fingers().size()); ++f) {
    if (f == thumb) continue;
    others.push_back(f);
    pointing += model.TipInPalm(f, full);
    knuckles += Knuckle(model, f, poses);
  }
  if (others.empty() || pointing.norm() < 1e-9) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d x = pointing.normalized();
  knuckles /= static_cast<double>(others.size());
  // The knuckle line (first to last non-thumb finger) is the palm's width; the thumb's
  // knuckle (often palmward of that line) only tells which way is toward the thumb.
  Eigen::Vector3d toward_thumb =
      Knuckle(model, others.front(), poses) - Knuckle(model, others.back(), poses);
  if (thumb >= 0) {
    const Eigen::Vector3d thumb_side = Knuckle(model, thumb, poses) - knuckles;
    if (others.size() < 2) toward_thumb = thumb_side;
    if (toward_thumb.dot(thumb_side) < 0) toward_thumb = -toward_thumb;
  }
  toward_thumb -= toward_thumb.dot(x) * x;
  if (toward_thumb.norm() < 1e-9) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = toward_thumb.normalized();
  r.col(2) = r.col(0).cross(r.col(1));
  return r;
}

}  // namespace teleop::mapping
