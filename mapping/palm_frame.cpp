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
    throw std::invalid_argument(std::string(what) + " must be a rotation matrix (orthonormal, det +1)");
  }
}

}  // namespace teleop::mapping
