#pragma once

#include <Eigen/Geometry>

#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Rotation from roll, pitch, yaw (rad), URDF convention: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw);
/// Roll, pitch, yaw (rad) of a rotation, URDF convention (inverse of RotationFromRpy).
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& rotation);

/// The human palm frame H from the pose of the calibration board placed where the palm
/// rests: `camera_from_board` (board frame: OpenCV's, x along the rows of corners, y along
/// the columns, z into the board) -> palm_from_camera. The palm frame is the board frame
/// turned so that z points out of the board toward the camera (x kept, y and z flipped),
/// origin at the board origin shifted by `origin_in_board_m`.
Eigen::Isometry3d PalmFromBoardPose(
    const Eigen::Isometry3d& camera_from_board,
    const Eigen::Vector3d& origin_in_board_m = Eigen::Vector3d::Zero());

/// Throws std::invalid_argument naming `what` unless `rotation` is a proper rotation
/// (orthonormal within 1e-6, determinant +1).
void CheckRotation(const Eigen::Matrix3d& rotation, const char* what);

/// R_RH read off the hand model at independent positions `home`: the human palm frame's x
/// (toward the fingers) goes to the direction from the palm root to the non-thumb fingertips,
/// its y (toward the thumb) to the line of those fingers' first own joints (knuckles), first
/// to last finger, turned toward the thumb's knuckle and made orthogonal to x; z = x cross y.
/// Identity when the model gives no direction (one finger, or all at the root).
Eigen::Matrix3d RobotFromHumanOf(const urdf::HandModel& model, const Eigen::VectorXd& home);

}  // namespace teleop::mapping
