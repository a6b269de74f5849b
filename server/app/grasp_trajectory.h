#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mapping/ik.h"
#include "mapping/trajectory_player.h"
#include "urdf/hand_model.h"

namespace teleop::server::app {

/// How far the pre-grasp opens each finger in contact, along its contacts' mean normal (m).
inline constexpr double kPreGraspOpenM = 0.02;
/// Fraction of the joint velocity limits the trajectory's timing plans for (the limiter
/// enforces the full limits anyway).
inline constexpr double kTrajectorySpeedFraction = 0.5;

/// A saved grasp as a trajectory of the independent joints from a start pose.
struct GraspTrajectory {
  std::vector<std::string> joint_names;  ///< independent joints, URDF names
  mapping::JointTrajectory trajectory;   ///< pre-grasp, then the grasp
};

/// The trajectory of a grasp record (server/app/grasp_library.h) from `start`: point 0 the
/// pre-grasp (each finger with contacts opened kPreGraspOpenM along their mean outward
/// normal, solved by the IK from the grasp; the others as in the grasp), point 1 the grasp.
/// Each segment takes SegmentDuration at kTrajectorySpeedFraction of `velocity_limits`, at
/// least 0.2 s. Throws std::invalid_argument on a malformed record or a joint it lacks.
GraspTrajectory MakeGraspTrajectory(const nlohmann::json& record, const urdf::HandModel& model,
                                    const mapping::IkOptions& ik,
                                    const Eigen::VectorXd& velocity_limits,
                                    const Eigen::VectorXd& start);

/// trajectory_msgs/JointTrajectory's shape: {"header":{"stamp":{"sec":0,"nanosec":0},
/// "frame_id"},"joint_names":[...],"points":[{"positions","velocities" (zeros: every point
/// is a stop),"accelerations":[],"effort":[],"time_from_start":{"sec","nanosec"}}]}.
nlohmann::json JointTrajectoryJson(const GraspTrajectory& trajectory, const std::string& frame_id);

}  // namespace teleop::server::app
