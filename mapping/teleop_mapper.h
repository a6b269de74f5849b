#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/link_stop.h"
#include "mapping/auto_home.h"
#include "mapping/ik.h"
#include "mapping/initializer.h"
#include "mapping/one_euro_filter.h"
#include "mapping/pinch_assist.h"
#include "mapping/safety.h"
#include "mapping/scene.h"
#include "mapping/trajectory_player.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Per-finger mapping parameters, indexed like HandModel::fingers().
struct FingerMappingOptions {
  double human_length_m = 0.075;  ///< operator's finger length (m)
  std::optional<double> k;        ///< unset: robot finger length / human_length_m
  /// Model finger index whose observation this finger uses (a `little` finger following
  /// the `ring` marker); -1: its own observation.
  int follow = -1;
  /// False for a finger with no marker of its own: it is never observed (unless it
  /// follows another) and never blocks initialization; it holds its home.
  bool marker = true;
};

/// Everything the mapper needs besides the hand model.
struct MapperOptions {
  std::vector<FingerMappingOptions> fingers;  ///< one per model finger (missing: defaults)
  /// R_RH: turns human palm axes into robot palm axes. Identity when the human palm frame
  /// is chosen with the robot palm's axes (x toward the fingers, y toward the thumb, z dorsal).
  Eigen::Matrix3d robot_from_human = Eigen::Matrix3d::Identity();
  InitOptions init;
  FilterOptions filter;
  SafetyOptions safety;
  SceneOptions scene;
  IkOptions ik;  ///< ik.locked_variables: joints held at their home value (robot.locked_joints)
  /// Per finger: radius of its fingertip's collision ball (m), the clearance scene objects
  /// keep the tip target at (missing: 0).
  std::vector<double> tip_radius_m;
  /// The hand's collision geometry. Set: with scene objects, every link that would still
  /// enter an object after the IK is stopped at contact (grasp::LinkStop, before the joint
  /// limiter). Null: only the fingertip targets keep out of the objects.
  std::shared_ptr<const grasp::HandCollision> collision;
  /// Robot start pose r_iR(0): independent joints in model.independent_joints() order.
  /// Empty: the model's HomePositions(). Initialization returns to it; the scene is placed
  /// from it. Must lie within the joint limits.
  Eigen::VectorXd home;
  /// robot.home "auto": every initialization replaces `home` with ChooseAutoHome's pose for
  /// the operator's measured start pose (`home` is the search's start and holds locked joints).
  bool auto_home = false;
  AutoHomeOptions auto_home_options;  ///< the motions and budget of the automatic start pose
  /// scene.pinch.assist: the closing pinch targets are drawn to a point both tips reach
  /// (PinchAssist). Always on with auto_home; this keeps it with a saved (explicit) home.
  bool pinch_assist = false;
  /// scene.button.push_axis "mapped": with no push axis set, the button is pushed along the
  /// mapped press R_RH (-z of H). Always on with auto_home; this keeps it with a saved home.
  bool mapped_push_axis = false;
};

/// Adult default human finger length (m) for a finger name (thumb 0.060, index 0.075,
/// middle 0.080, ring 0.075, little 0.060; others 0.075).
double DefaultHumanLength(const std::string& finger);

/// One frame of fingertips, human palm frame, indexed like HandModel::fingers().
struct HandObservation {
  int64_t stamp_ns = 0;  ///< capture stamp
  std::vector<TipSample> tips;
};

/// What a finger is doing this frame.
enum class FingerState {
  kTracked,         ///< seen and followed
  kOutOfWorkspace,  ///< seen, target beyond reach: tip at the nearest reachable point
  kHeld,            ///< not seen (or the hand is held): last command kept
  kLost,            ///< not seen for longer than the lost timeout: still holding
};

/// Name of a FingerState: "tracked", "out_of_workspace", "held", "lost".
const char* FingerStateName(FingerState state);

/// Per-finger status of one frame.
struct FingerStatus {
  std::string name;
  FingerState state = FingerState::kHeld;
  bool detected = false;
  bool out_of_workspace = false;
  double clamp_distance_m = 0.0;  ///< target to reached tip, when out of workspace (m)
  double k = 1.0;                 ///< the mapping ratio in use
  Eigen::Vector3d target_in_palm = Eigen::Vector3d::Zero();  ///< mapped target r_iR(t), m
  /// How far the mapped target is inside a scene object (m): the grip, 0 when free.
  double squeeze_m = 0.0;
  Eigen::Vector3d tip_in_palm = Eigen::Vector3d::Zero();  ///< commanded tip (FK), m
};

/// Hand status of one frame.
struct HandStatus {
  bool initialized = false;
  bool initializing = false;
  double init_progress = 0.0;  ///< 0..1 while initializing
  std::string init_refusal;    ///< reason of the last refused initialization, empty if none
  bool estop = false;
  bool clutch = false;
  bool stale = false;       ///< no frame for longer than the stale timeout
  bool playing = false;     ///< a trajectory (a saved grasp) drives the hand
  std::string hold_reason;  ///< why the whole hand holds, empty when it follows
};

/// The mapper's output for one frame (or one Tick).
struct MapperOutput {
  int64_t stamp_ns = 0;
  Eigen::VectorXd positions;   ///< independent joints, model.independent_joints() order
  Eigen::VectorXd velocities;  ///< commanded step / dt, rad/s (0 when dt is 0)
  std::vector<FingerStatus> fingers;
  HandStatus hand;
  SceneState scene;
  double ik_us = 0.0;  ///< time spent in IK for this output, microseconds
  /// Joints (mimic followers included) outside their URDF position limits or faster than
  /// their velocity limit in this output (HandModel::CountLimitViolations); 0 when safe.
  int limit_violations = 0;
};

/// The paper's incremental master-slave mapping with initialization, smoothing, IK and
/// the safety rules of DESIGN.md §8. Not thread-safe.
class TeleopMapper {
 public:
  /// Throws std::invalid_argument on bad options (e.g. k <= 0, R_RH not a rotation).
  TeleopMapper(const urdf::HandModel& model, MapperOptions options);

  /// Maps one frame; returns the joint command and the status.
  MapperOutput Update(const HandObservation& observation);
  /// Called when no frame came: after the stale timeout since the last frame's stamp the
  /// whole hand holds. `now_ns` is in the clock of the frame stamps.
  MapperOutput Tick(int64_t now_ns);

  /// Starts (or restarts) initialization; frames feed it until done or refused.
  void StartInitialization();
  /// Freezes the output until Resume().
  void EStop();
  /// Leaves e-stop; every finger re-anchors at its next observation.
  void Resume();
  /// Engaged: the mapping pauses (the hand holds); released: re-anchors, no jump.
  void SetClutch(bool engaged);
  /// Sets k of finger `finger` (unset: default ratio); re-anchors that finger. Throws
  /// std::invalid_argument if k <= 0 or the index is out of range.
  void SetK(int finger, std::optional<double> k);
  /// Sets the human finger length used by the default k; re-anchors. Throws if <= 0.
  void SetHumanLength(int finger, double length_m);
  /// Sets R_RH; re-anchors every finger. Throws std::invalid_argument if not a rotation.
  void SetRobotFromHuman(const Eigen::Matrix3d& rotation);
  /// Replaces the filter parameters (history kept).
  void SetFilterOptions(const FilterOptions& options);
  /// Replaces the safety options. Throws std::invalid_argument on a bad value.
  void SetSafetyOptions(const SafetyOptions& options);
  /// Replaces the initialization options. Throws std::invalid_argument on a bad value.
  void SetInitOptions(const InitOptions& options);
  /// Replaces the scene (button, pinch). Throws std::invalid_argument on a bad value.
  void SetSceneOptions(const SceneOptions& options);
  /// Replaces the start pose (empty: the model's HomePositions()) and re-places the scene
  /// (robot.home "auto" off);
  /// an initialized hand returns to it (velocity-limited) and re-anchors. Throws
  /// std::invalid_argument on a wrong size or a position outside the joint limits.
  void SetHome(const Eigen::VectorXd& home);
  /// Turns robot.home "auto" on or off; the start pose is chosen at the next initialization
  /// (off: the home in force stays until SetHome). The pinch assist and the mapped push axis
  /// follow at once.
  void SetAutoHome(bool enabled);
  /// Turns the pinch assist and the mapped push axis on or off for an explicit home (both
  /// stay on with robot.home "auto"); re-places the scene.
  void SetTaskAids(bool pinch_assist, bool mapped_push_axis);
  /// Holds the independent joints `variables` at their home value from now on (the IK
  /// no longer moves them; they return home velocity-limited). Throws
  /// std::invalid_argument for an index out of range.
  void SetLockedJoints(const std::vector<int>& variables);
  /// Every finger re-anchors at its next observation (e.g. the palm frame changed).
  void Reanchor();
  /// Plays `trajectory` from the command in force, under the same position and velocity
  /// limits, driven by the frames' stamps: the operator's hand is ignored until it ends or
  /// CancelPlay(), then every finger re-anchors (no jump, as after a clutch). EStop() stops
  /// it. Throws std::invalid_argument on a bad trajectory or before initialization.
  void Play(const JointTrajectory& trajectory);
  /// Stops a playing trajectory where it is (every finger re-anchors); no-op if none plays.
  void CancelPlay();
  /// Whether a trajectory is playing.
  bool playing() const { return player_.has_value(); }

  /// The k in use for each finger.
  std::vector<double> k() const;
  const MapperOptions& options() const { return options_; }
  const urdf::HandModel& model() const { return model_; }
  const Scene& scene() const { return scene_; }
  /// The last automatic start pose chosen (home empty before the first auto initialization).
  const AutoHomeResult& auto_home() const { return auto_home_; }
  /// Wall time of the last automatic start pose choice (ms; 0 before any).
  double auto_home_ms() const { return auto_home_ms_; }
  /// The last output (home pose before any frame).
  const MapperOutput& last() const { return last_; }

 private:
  void AnchorFinger(int finger, const Eigen::Vector3d& observed_h);
  void FinishInitialization();
  /// robot.home "auto": chooses and installs the start pose from the initializer's mean.
  void ChooseHome();
  /// Builds the pinch assist when it is on (auto_home or pinch_assist) for the pinch fingers,
  /// else drops it.
  void ResetPinchAssist();
  /// `scene` as placed: with robot.home "auto" (or mapped_push_axis) and no push axis, the
  /// button is pushed along the mapped press, R_RH (-z of H).
  SceneOptions PlacedScene(SceneOptions scene) const;
  void MapFingers(const std::vector<Eigen::Vector3d>& filtered, const HandObservation& obs,
                  Eigen::VectorXd& desired);
  /// Stops the links of `desired` that would enter a scene object (options_.collision).
  void StopLinksAtContact(Eigen::VectorXd& desired, double dt_s);
  MapperOutput MakeOutput(int64_t stamp_ns, double dt_s, const Eigen::VectorXd& previous);

  urdf::HandModel model_;
  MapperOptions options_;
  HandIk ik_;
  JointLimiter limiter_;
  Initializer initializer_;
  Scene scene_;
  std::vector<OneEuroFilter3> filters_;
  std::vector<double> robot_length_m_;

  Eigen::VectorXd commanded_;  ///< independent joint command in force
  bool initialized_ = false, estop_ = false, clutch_ = false, stale_ = false;
  bool have_stamp_ = false, homing_ = false;
  int64_t last_stamp_ns_ = 0;
  struct FingerTrack {
    bool anchored = false;
    Eigen::Vector3d anchor_h = Eigen::Vector3d::Zero();  ///< r_iH(0)
    Eigen::Vector3d anchor_r = Eigen::Vector3d::Zero();  ///< r_iR(0)
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    bool seen_ever = false;
    int64_t last_seen_ns = 0;
    bool detected = false;
    bool clamped = false;
    double clamp_distance_m = 0.0;
    double squeeze_m = 0.0;
  };
  std::vector<FingerTrack> tracks_;
  std::optional<TrajectoryPlayer> player_;
  double play_elapsed_s_ = 0.0;
  MapperOutput last_;
  double last_ik_us_ = 0.0;
  AutoHomeResult auto_home_;
  double auto_home_ms_ = 0.0;
  std::optional<PinchAssist> pinch_assist_;   ///< auto_home or pinch_assist: the pinch meets
  std::vector<Eigen::Vector3d> targets_;      ///< MapFingers' IK targets (reused)
  std::vector<FingerIkResult> ik_results_;    ///< MapFingers' IK results (reused)
  std::optional<grasp::LinkStop> link_stop_;  ///< built for link_stop_for_'s objects
  std::shared_ptr<const SceneGeometry> link_stop_for_;
};

}  // namespace teleop::mapping
