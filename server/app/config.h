#pragma once

#include <Eigen/Geometry>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mapping/palm_motion.h"
#include "mapping/teleop_mapper.h"
#include "server/app/robot_output_config.h"
#include "urdf/hand_model.h"
#include "vision/fingertip.h"

namespace teleop::server::app {

/// One row of the finger table: finger <-> marker <-> URDF tip link, and its mapping.
struct FingerConfig {
  std::string name;      ///< "thumb", "index", ...
  std::string tip_link;  ///< URDF link of the fingertip
  int marker_edges = 0;  ///< edge count of its marker (3..8); 0: no marker (follows or holds)
  double human_length_m = 0.075;
  std::optional<double> k;  ///< unset (null): robot length / human length
  /// Finger whose marker this one follows (e.g. "ring" for "little"); empty: none.
  std::string follow;
  /// The fingertip point in the tip link's frame, m (urdf::FingerSpec::tip_offset).
  Eigen::Vector3d tip_offset_m = Eigen::Vector3d::Zero();
};

/// The --config file of DESIGN.md §6, resolved. Every key is optional:
/// {"fingers":{NAME:{"tip_link","tip_offset_m":[x,y,z],"marker_edges"|null,"human_length_m","k",
///                  "follow"|null}|null},
///  (a finger set to null is removed from the table)
///  "palm":{"palm_from_camera"|"camera_from_palm":{"translation_m":[x,y,z],
///          "rotation":[[3x3]] | "rpy":[r,p,y]}, "R_RH":[[3x3]] | {"rpy":[r,p,y]}},
///  "init":{"frames","max_spread_m"},
///  "filter":{"enabled","min_cutoff_hz","beta","d_cutoff_hz"},
///  "safety":{"lost_timeout_s","stale_timeout_s","max_dt_s","velocity_scale","default_velocity",
///          "workspace_tolerance_m"},
///  "scene":{"button":{"top_center_m":[x,y,z]|null,"push_axis":[x,y,z]|"mapped"|null,"finger",
///           "offset_m","half_width_m","travel_m","threshold_m"},
///           "pinch":{"fingers":[A,B],"threshold_m","assist":bool}},
///  "robot":{"home":"auto"|{JOINT:rad|null},"locked_joints":[JOINT,...],
///           "auto_home":{JOINT:rad} (read-only report of the chosen pose, ignored)},
///  "robot_output":{...} (RobotOutputConfig: what --robot foxglove:/rosbridge: sends)}
struct TeleopConfig {
  std::vector<FingerConfig> fingers;  ///< in order; default: the BH4 table
  /// Human palm frame H. Unset: the synthetic operator's palm (the demo works as is).
  std::optional<Eigen::Isometry3d> palm_from_camera;
  Eigen::Matrix3d robot_from_human = Eigen::Matrix3d::Identity();  ///< R_RH
  mapping::InitOptions init;
  mapping::FilterOptions filter;
  mapping::SafetyOptions safety;
  mapping::SceneOptions scene;
  /// palm_motion: whole-hand motion warning (threshold_m, settle_speed_mps, settle_s) and
  /// auto_clutch (hold the robot until the hand settles, then re-anchor).
  mapping::PalmMotionOptions palm_motion;
  /// robot.home: robot start pose, independent joint name -> position (rad or m); joints
  /// not listed start at the URDF home (0 clamped into the limits). Checked against the
  /// model by MapperOptionsFor.
  std::map<std::string, double> robot_home;
  /// robot.home "auto": the start pose is chosen at each initialization from the operator's
  /// start pose (mapping::ChooseAutoHome); GET config reports it as robot.auto_home.
  bool robot_home_auto = false;
  /// scene.pinch.assist: the pinch assist with an explicit robot.home ("auto" has it anyway).
  bool pinch_assist = false;
  /// scene.button.push_axis "mapped": pushed along R_RH (0,0,-1) with an explicit robot.home
  /// ("auto" does it anyway when no push axis is set).
  bool push_axis_mapped = false;
  /// robot.locked_joints: independent joints held at their home value (e.g. a wrist).
  std::vector<std::string> locked_joints;
  /// robot_output: message type, joint order, offset/scale, rate of --robot foxglove:/rosbridge:.
  RobotOutputConfig robot_output;
};

/// The built-in defaults: thumb/index/middle/ring, <f>_tip, edges 3/4/5/6, human lengths
/// 0.060/0.075/0.080/0.075 m, k null, R_RH identity.
TeleopConfig DefaultConfig();

/// Applies the JSON `patch` on top of `base`. Throws std::invalid_argument naming the key,
/// e.g. "config: fingers.index.k must be a number or null", "config: unknown key 'palm.foo'".
TeleopConfig ApplyConfigJson(const TeleopConfig& base, const nlohmann::json& patch);
/// Reads a --config file (JSON) over the defaults. Throws std::runtime_error naming the file.
TeleopConfig LoadConfigFile(const std::string& path);
/// The whole configuration as JSON (same keys as the file; round-trips through ApplyConfigJson).
nlohmann::json ConfigToJson(const TeleopConfig& config);

/// Finger table for HandModel::FromFile.
std::vector<urdf::FingerSpec> FingerSpecs(const TeleopConfig& config);
/// Finger <-> marker table for vision.
std::vector<vision::FingerMarker> FingerMarkers(const TeleopConfig& config);
/// Mapper options for `model` (whose fingers were loaded from FingerSpecs(config)). Throws
/// std::invalid_argument naming the key when robot.home names a joint that is not an
/// independent joint of `model` or a position outside its limits.
mapping::MapperOptions MapperOptionsFor(const TeleopConfig& config, const urdf::HandModel& model);

/// Transform JSON {"translation_m":[x,y,z],"rotation":[[...]]} or {"...","rpy":[r,p,y]}.
/// Throws std::invalid_argument naming `where`.
Eigen::Isometry3d TransformFromJson(const nlohmann::json& j, const std::string& where);
nlohmann::json TransformToJson(const Eigen::Isometry3d& transform);
/// Rotation JSON: a 3x3 array of rows, or {"rpy":[r,p,y]}, or {"matrix":[[...]]}.
Eigen::Matrix3d RotationFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace teleop::server::app
