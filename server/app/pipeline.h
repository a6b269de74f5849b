#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mapping/teleop_mapper.h"
#include "server/app/config.h"
#include "server/app/grasp_monitor.h"
#include "server/app/robot_output.h"
#include "urdf/hand_model.h"
#include "vision/fingertip.h"
#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"
#include "vision/stereo_matcher.h"

namespace teleop::server::app {

/// Wall time spent in each stage of one frame, microseconds.
struct StageTimings {
  double detect_us = 0.0;  ///< marker detection, both images
  double match_us = 0.0;   ///< left/right matching + triangulation
  double map_us = 0.0;     ///< palm frame, filter, mapping, safety, scene (IK excluded)
  double ik_us = 0.0;      ///< inverse kinematics, whole hand
  double total_us = 0.0;
};

/// Everything one frame produced.
struct FrameResult {
  int64_t frame = 0;        ///< source frame index
  int64_t stamp_ns = 0;     ///< capture stamp (of the later camera, when they are skewed)
  int64_t skew_ns = 0;      ///< the right camera's capture time minus the left's
  bool calibrated = false;  ///< a stereo calibration is in use (else nothing is triangulated)
  bool from_tick = false;   ///< produced by Tick (no new frame), not by Process
  /// Per finger of the finger table, camera frame (DESIGN.md §6 fingertips).
  std::vector<vision::FingertipObservation> fingertips;
  vision::MarkerList left_markers, right_markers;  ///< all markers found in each image
  /// The dark candidates refused in each image, with why (shown on the page's overlay).
  std::vector<vision::RefusedMarker> left_refused, right_refused;
  std::vector<std::string> joint_names;        ///< independent joints, URDF names
  std::vector<std::string> mimic_joint_names;  ///< mimic joints, URDF names
  Eigen::VectorXd mimic_positions;             ///< their positions (rule applied)
  Eigen::VectorXd mimic_velocities;            ///< their velocities (rule applied), /s
  std::string root_link;                       ///< the URDF's root link (robot palm frame R)
  std::vector<std::string> link_names;         ///< every URDF link, document order
  /// Pose of each link of link_names in the root frame (FK of the commanded positions).
  std::vector<Eigen::Isometry3d> link_poses;
  mapping::MapperOutput mapping;    ///< joint command, finger/hand status, scene
  mapping::PalmMotion palm_motion;  ///< whole-hand motion since initialization (config palm_motion)
  GraspState grasp;  ///< contacts and grasp quality (active only when the scene has objects)
  StageTimings timings;
  std::string
      vision_error;  ///< why this frame's images could not be used (e.g. wrong size), else empty
  /// What the vision step made of this frame's images (kOk for ProcessObservations and Tick).
  vision::StereoStatus vision_status = vision::StereoStatus::kOk;
};

/// The inputs that changed a Pipeline's mapper state since the Pipeline was built, in
/// order: fingertip observations, stale ticks, init / e-stop / resume / clutch, config
/// and palm-frame edits, re-anchors. Fed, in order, into a Pipeline built with the same
/// config (ReplayJournalEntry), they reproduce its joint states exactly; a recording
/// started mid-run keeps them in DIR/replay.jsonl (DESIGN.md §6). At most kMaxEntries are
/// kept (bounded memory); past that exact() is false and nothing more is kept.
class PipelineJournal {
 public:
  static constexpr size_t kMaxEntries = 36000;  ///< 10 min at 60 Hz (~10 MB)

  /// Forgets everything; `config` is the ConfigToJson of the Pipeline's starting config.
  void Reset(nlohmann::json config);
  /// Appends one entry {"op":...}; also hands it to the sink, if any.
  void Add(const nlohmann::json& entry);
  /// {"version":1,"config":...,"exact":bool,"entries":N}.
  nlohmann::json Header() const;
  /// The kept entries, each one JSON line.
  const std::vector<std::string>& lines() const { return lines_; }
  bool exact() const { return exact_; }
  /// Every later entry is also given to `sink` (empty: none), e.g. a recording.
  void set_sink(std::function<void(const nlohmann::json&)> sink) { sink_ = std::move(sink); }

 private:
  nlohmann::json config_;
  std::vector<std::string> lines_;
  bool exact_ = true;
  std::function<void(const nlohmann::json&)> sink_;
};

/// One stereo frame in -> joint state out: detect, match, triangulate, camera -> human
/// palm, TeleopMapper (filter, mapping, IK, safety, scene). Not thread-safe: every method
/// is called from one thread (the server's pipeline thread), or under one lock.
class Pipeline {
 public:
  /// `model` loaded with FingerSpecs(config); `calibration` may be absent (nothing is
  /// triangulated until SetCalibration). Unset config.palm_from_camera: the synthetic
  /// operator's palm frame. Throws std::invalid_argument on a bad config.
  /// `collision`: the hand's collision geometry for contacts with scene objects (null: none).
  Pipeline(urdf::HandModel model, std::optional<vision::StereoCalibration> calibration,
           TeleopConfig config, std::shared_ptr<const grasp::HandCollision> collision = nullptr);
  /// Loads the URDF at `urdf_path` (and its collision geometry) with the config's finger
  /// table, then as above.
  static std::unique_ptr<Pipeline> Create(const std::string& urdf_path,
                                          std::optional<vision::StereoCalibration> calibration,
                                          TeleopConfig config);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Processes one frame (images may be grey or BGR): Track, then ProcessObservations.
  /// Never throws on per-frame problems (they are vision_status / vision_error).
  FrameResult Process(const vision::StereoFrame& frame);
  /// The vision step of Process alone (vision::StereoTracker: detect both images, match,
  /// triangulate; camera frame). Changes no mapper state; `bench` times this call.
  vision::StereoResult Track(const vision::StereoFrame& frame);
  /// Forgets the image tracks that seed the search windows (and carry a camera skew): the
  /// next frame is searched whole and tracked as by a new Pipeline, so a recording that
  /// starts here replays to the same fingertips (a window's local levels differ from the
  /// full frame's by micrometres).
  void RestartTracking();
  /// Maps already triangulated fingertips (camera frame, e.g. a replay or a test) as if
  /// frame `frame` had produced them: camera -> palm -> TeleopMapper.
  FrameResult ProcessObservations(int64_t frame, int64_t stamp_ns,
                                  const std::vector<vision::FingertipObservation>& fingertips);
  /// Called when no frame came; `now_ns` is std::chrono::steady_clock time (ns). After
  /// safety.stale_timeout_s without a frame the hand holds and status says why.
  FrameResult Tick(int64_t now_ns);
  /// Tick with `mapper_ns` already in the clock of the frame stamps (journal replay).
  FrameResult TickAt(int64_t mapper_ns);

  void StartInitialization();    ///< the operator holds still; frames feed it
  void EStop();                  ///< freezes the output until Resume()
  void Resume();                 ///< leaves e-stop, re-anchors (no jump)
  void SetClutch(bool engaged);  ///< pause the mapping / resume from the new pose
  void Reanchor();               ///< every finger re-anchors at its next observation
  /// Plays a joint trajectory in place of the operator's hand (TeleopMapper::Play). Throws
  /// std::invalid_argument on a bad trajectory or before initialization.
  void PlayTrajectory(const mapping::JointTrajectory& trajectory);
  /// Stops a playing trajectory where it is, re-anchored (TeleopMapper::CancelPlay).
  void CancelTrajectory();
  /// Grasp quality on a worker thread (GraspMonitor::SetAsynchronous); `serve` turns it on,
  /// `track` keeps every frame's quality its own.
  void SetAsynchronousQuality(bool asynchronous);

  /// {"fingers":{NAME:{"k","k_default","human_length_m","robot_length_m"}},
  ///  "R_RH":{"matrix":[[...]],"rpy":[r,p,y]}}
  nlohmann::json GetMapping() const;
  /// Accepts {"fingers":{NAME:{"k":number|null,"human_length_m":number}},"R_RH":...}
  /// (any subset). Throws std::invalid_argument naming the key; nothing changes then.
  void SetMapping(const nlohmann::json& patch);
  /// The configuration in force (ConfigToJson).
  nlohmann::json GetConfig() const;
  /// Applies a config patch live (mapping, palm, init, filter, safety, scene). The finger
  /// table's tip_link / marker_edges cannot change live. Throws std::invalid_argument.
  void SetConfig(const nlohmann::json& patch);

  void SetCalibration(const vision::StereoCalibration& calibration);
  bool calibrated() const;
  /// Sets the human palm frame H (p_palm = palm_from_camera * p_camera); re-anchors.
  void SetPalmFromCamera(const Eigen::Isometry3d& palm_from_camera);
  /// Sets H from the calibration board's pose (camera_from_board, OpenCV board frame).
  void SetPalmFromBoardPose(const Eigen::Isometry3d& camera_from_board);
  const Eigen::Isometry3d& palm_from_camera() const;

  const urdf::HandModel& model() const;
  const TeleopConfig& config() const;
  const mapping::TeleopMapper& mapper() const;
  /// The hand's collision geometry (null if none was loaded).
  const std::shared_ptr<const grasp::HandCollision>& collision() const;
  /// The mapper-input journal since construction (see PipelineJournal).
  PipelineJournal& journal();
  const PipelineJournal& journal() const;

 private:
  void ApplyPalm(const Eigen::Isometry3d& palm_from_camera);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Applies one journal entry (PipelineJournal) to `pipeline`. Throws std::invalid_argument
/// on a malformed entry or an unknown op.
void ReplayJournalEntry(Pipeline& pipeline, const nlohmann::json& entry);

/// A recording's DIR/replay.jsonl, read back: the header, the entries from before the
/// recording started, and the entries made while recording, each with the recorded
/// frame index it precedes ("at").
struct RecordedJournal {
  nlohmann::json header;
  std::vector<nlohmann::json> preroll;
  std::vector<std::pair<int64_t, nlohmann::json>> live;
};
/// Reads DIR/replay.jsonl; nullopt if there is none. A torn last line (a recording cut
/// off mid-write) is ignored. Throws std::runtime_error naming the line if another is
/// malformed.
std::optional<RecordedJournal> ReadRecordedJournal(const std::string& dir);

/// The DESIGN.md §6 track line: frame, stamp_ns, fingertips, joint_state, status, scene;
/// plus left_stamp_ns and right_stamp_ns when the cameras exposed apart (skew_ns != 0).
nlohmann::json TrackLine(const FrameResult& result);
/// /hand/joint_states, sensor_msgs/msg/JointState: header {stamp{sec,nanosec} = capture stamp +
/// `epoch_offset_ns` (the Unix epoch when published), frame_id the URDF root link}, name,
/// position, velocity (independent joints; `include_mimic` appends the mimic joints to each),
/// effort (always empty: no effort is commanded or measured).
nlohmann::json JointStatesMsg(const FrameResult& result, bool include_mimic = false,
                              int64_t epoch_offset_ns = 0);
/// /tf, tf2_msgs/msg/TFMessage: one transform per link but the root, each from the root link
/// to that link (metres, unit quaternion), stamped like JointStatesMsg.
nlohmann::json TfMsg(const FrameResult& result, int64_t epoch_offset_ns);
/// /hand/fingertips, visualization_msgs/msg/MarkerArray in the root frame: once the mapping
/// is initialized, per finger i a sphere at the commanded tip (id 2i, green) and one at the
/// mapped target (id 2i+1, orange), 8 mm; before, one DELETEALL marker.
nlohmann::json FingertipMarkersMsg(const FrameResult& result, int64_t epoch_offset_ns);
/// sensor_msgs/msg/CompressedImage as rosbridge sends it: header {stamp from `stamp_ns`,
/// `frame_id`}, format "jpeg", data the JPEG bytes in base64.
nlohmann::json CompressedImageMsg(const std::string& jpeg, int64_t stamp_ns,
                                  const std::string& frame_id);
/// builtin_interfaces/msg/Time {"sec","nanosec"} of `stamp_ns` (nanosec in [0, 1e9)).
nlohmann::json RosTime(int64_t stamp_ns);
/// Standard base64 (RFC 4648, with '=' padding) of `bytes`.
std::string Base64(const std::string& bytes);
/// /vision/markers: {"left":[{finger,edges,centroid,outline}],"right":[...],
/// "matched":[{finger,position_m,epipolar_px}]}.
nlohmann::json MarkersMsg(const FrameResult& result,
                          const std::vector<vision::FingerMarker>& table);
/// /status: calibrated, initialized, initializing, init_progress, init_refusal, estop,
/// clutch, stale, playing (a grasp trajectory drives the hand), hold_reason, limit_violations
/// (this frame, any joint), fingers [{finger,state,detected,out_of_workspace,
/// clamp_distance_m,k}].
nlohmann::json StatusMsg(const FrameResult& result);
/// /scene: {"button":{"pressed","by"(null if none),"depression_m"},
/// "pinch":{"closed","distance_m"},"geometry":SceneGeometryJson (null if the state has none)}.
/// The geometry is in every message so a viewer draws the scene exactly where the server
/// tests it and needs no copy of the defaults. `include_geometry` false leaves it out (the
/// DESIGN.md §6 track line's "scene").
nlohmann::json SceneMsg(const mapping::SceneState& scene, bool include_geometry = true);
/// SceneMsg of a frame plus, when its scene has objects, GraspStateJson's contacts,
/// squeeze_m and quality.
nlohmann::json FrameSceneMsg(const FrameResult& result, bool include_geometry = true);
/// The resolved scene geometry, robot palm frame (the URDF root), metres:
/// {"button":{"top_center_m":[x,y,z] (top face centre at rest),"push_axis":[x,y,z] (unit,
/// into the button),"half_width_m" (radius of the round top face around the axis),
/// "travel_m" (spring travel),"threshold_m" (pressed at this depression),"placed_for"
/// (the finger whose home tip placed it; null when configured)},
/// "pinch":{"fingers":[A,B],"threshold_m" (closed below this tip distance)},
/// "objects":[PlacedObjectJson...],"contact_margin_m",
/// "home":{"name":[...],"position":[...]} (the start pose the scene was placed from:
/// independent joints, rad or m)}.
nlohmann::json SceneGeometryJson(const mapping::SceneGeometry& geometry);
/// /stats part of one frame: timings in microseconds.
nlohmann::json TimingsJson(const StageTimings& timings);
/// The robot command of a frame (independent joints, capture stamp).
JointCommand CommandFrom(const FrameResult& result);

}  // namespace teleop::server::app
