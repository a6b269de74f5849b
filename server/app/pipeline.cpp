#include "server/app/pipeline.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <utility>

#include "common/steady_clock.h"
#include "mapping/palm_frame.h"
#include "vision/synthetic_world.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double MicrosSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

bool SameFingerTable(const TeleopConfig& a, const TeleopConfig& b) {
  if (a.fingers.size() != b.fingers.size()) return false;
  for (size_t i = 0; i < a.fingers.size(); ++i) {
    if (a.fingers[i].name != b.fingers[i].name || a.fingers[i].tip_link != b.fingers[i].tip_link ||
        a.fingers[i].tip_offset_m != b.fingers[i].tip_offset_m ||
        a.fingers[i].marker_edges != b.fingers[i].marker_edges ||
        a.fingers[i].follow != b.fingers[i].follow)
      return false;
  }
  return true;
}

}  // namespace

// The hand's collision geometry (links stopped at contact) and its fingertip ball radii, per
// finger (objects keep the tip targets that far out).
static mapping::MapperOptions WithTipRadii(
    mapping::MapperOptions options, const std::shared_ptr<const grasp::HandCollision>& collision,
    const urdf::HandModel& model) {
  if (!collision) return options;
  options.collision = collision;
  for (const auto& finger : model.fingers())
    options.tip_radius_m.push_back(collision->TipRadius(finger.tip_link));
  return options;
}

struct Pipeline::Impl {
  Impl(urdf::HandModel m, std::optional<vision::StereoCalibration> calib, TeleopConfig c,
       std::shared_ptr<const grasp::HandCollision> collision)
      : model(std::move(m)),
        calibration(std::move(calib)),
        config(std::move(c)),
        palm_from_camera(config.palm_from_camera ? *config.palm_from_camera
                                                 : vision::SyntheticPalmFromCamera()),
        mapper(model, WithTipRadii(MapperOptionsFor(config, model), collision, model)),
        grasp_monitor(std::move(collision), model),
        markers(FingerMarkers(config)),
        tracker(markers),
        palm_motion(config.palm_motion) {
    if (calibration) tracker.SetCalibration(*calibration);
    journal.Reset(ConfigToJson(config));
    for (int j : model.independent_joints()) joint_names.push_back(model.joints()[j].name);
    for (size_t j = 0; j < model.joints().size(); ++j) {
      const auto& joint = model.joints()[j];
      if (joint.mimic && joint.type != urdf::JointType::kFixed) {
        mimic_joints.push_back(static_cast<int>(j));
        mimic_names.push_back(joint.name);
      }
    }
  }

  urdf::HandModel model;
  std::optional<vision::StereoCalibration> calibration;
  TeleopConfig config;
  Eigen::Isometry3d palm_from_camera;
  mapping::TeleopMapper mapper;
  mutable GraspMonitor grasp_monitor;
  std::vector<vision::FingerMarker> markers;
  std::vector<std::string> joint_names, mimic_names;
  std::vector<int> mimic_joints;
  vision::StereoTracker tracker;
  mapping::PalmMotionDetector palm_motion;
  bool palm_clutched = false;  ///< the clutch is engaged by palm_motion's auto-clutch
  bool have_frame = false;
  int64_t last_frame = 0, last_stamp_ns = 0, last_arrival_ns = 0;
  PipelineJournal journal;

  /// Whole-hand motion against the tips at initialization (and after each re-anchor); with
  /// auto_clutch, engages the clutch while the moved hand settles and releases it after.
  mapping::PalmMotion WatchPalm(const mapping::HandObservation& obs) {
    std::map<std::string, Eigen::Vector3d> tips;
    for (size_t i = 0; i < obs.tips.size(); ++i)
      if (obs.tips[i].detected) tips[model.fingers()[i].name] = obs.tips[i].position_m;
    const mapping::HandStatus& hand = mapper.last().hand;
    if (!hand.initialized || (hand.clutch && !palm_clutched)) {
      palm_motion.Reset({});  // no reference until initialized, none while the operator clutches
      return {};
    }
    if (!palm_motion.has_reference()) palm_motion.Reset(tips);
    const mapping::PalmMotion verdict = palm_motion.Update(obs.stamp_ns, tips);
    if (verdict.clutch && !hand.clutch) {
      mapper.SetClutch(true);
      palm_clutched = true;
    } else if (verdict.reanchor && palm_clutched) {
      mapper.SetClutch(false);  // releasing re-anchors on the new place
      palm_clutched = false;
    }
    return verdict;
  }

  void Fill(FrameResult& r, const mapping::MapperOutput& out) const {
    r.calibrated = calibration.has_value();
    r.joint_names = joint_names;
    r.mimic_joint_names = mimic_names;
    const Eigen::VectorXd full = model.FullPositions(out.positions);
    r.mimic_positions.resize(static_cast<Eigen::Index>(mimic_joints.size()));
    for (size_t i = 0; i < mimic_joints.size(); ++i)
      r.mimic_positions[static_cast<Eigen::Index>(i)] = full[mimic_joints[i]];
    // The mimic rule is affine, so the followers' velocities are the rule's linear part.
    if (out.velocities.size() == out.positions.size()) {
      const Eigen::VectorXd moved = model.FullPositions(out.positions + out.velocities);
      r.mimic_velocities.resize(static_cast<Eigen::Index>(mimic_joints.size()));
      for (size_t i = 0; i < mimic_joints.size(); ++i)
        r.mimic_velocities[static_cast<Eigen::Index>(i)] =
            moved[mimic_joints[i]] - full[mimic_joints[i]];
    }
    r.root_link = model.links()[static_cast<size_t>(model.root_link())].name;
    r.link_names.clear();
    for (const auto& link : model.links()) r.link_names.push_back(link.name);
    r.link_poses = model.LinkPosesInRoot(full);
    r.mapping = out;
    r.timings.ik_us = out.ik_us;
    r.grasp = grasp_monitor.Evaluate(out.scene.geometry, out.positions);
  }
};

Pipeline::Pipeline(urdf::HandModel model, std::optional<vision::StereoCalibration> calibration,
                   TeleopConfig config, std::shared_ptr<const grasp::HandCollision> collision)
    : impl_(std::make_unique<Impl>(std::move(model), std::move(calibration), std::move(config),
                                   std::move(collision))) {}

std::unique_ptr<Pipeline> Pipeline::Create(const std::string& urdf_path,
                                           std::optional<vision::StereoCalibration> calibration,
                                           TeleopConfig config) {
  urdf::HandModel model = urdf::HandModel::FromFile(urdf_path, FingerSpecs(config));
  auto collision = grasp::HandCollision::FromFile(urdf_path, model);
  for (const std::string& skipped : collision->skipped_meshes())
    std::cerr << "warning: " << skipped << " (left out of the contacts)\n";
  return std::make_unique<Pipeline>(std::move(model), std::move(calibration), std::move(config),
                                    std::move(collision));
}

Pipeline::~Pipeline() = default;

FrameResult Pipeline::ProcessObservations(
    int64_t frame, int64_t stamp_ns, const std::vector<vision::FingertipObservation>& fingertips) {
  const auto t0 = Clock::now();
  Impl& s = *impl_;
  mapping::HandObservation obs;
  obs.stamp_ns = stamp_ns;
  obs.tips.resize(s.model.fingers().size());
  for (const auto& f : fingertips) {
    const int index = s.model.FingerIndex(f.finger);
    if (index < 0 || !f.detected) continue;
    const Eigen::Vector3d in_camera(f.position_m[0], f.position_m[1], f.position_m[2]);
    obs.tips[static_cast<size_t>(index)] = {true, s.palm_from_camera * in_camera};
  }
  json tips = json::object();
  for (const auto& f : fingertips) {
    const bool finite = std::isfinite(f.position_m[0]) && std::isfinite(f.position_m[1]) &&
                        std::isfinite(f.position_m[2]);
    if (f.detected && finite && s.model.FingerIndex(f.finger) >= 0) tips[f.finger] = f.position_m;
  }
  s.journal.Add(
      {{"op", "observe"}, {"frame", frame}, {"stamp_ns", stamp_ns}, {"tips", std::move(tips)}});
  FrameResult r;
  r.frame = frame;
  r.stamp_ns = stamp_ns;
  r.fingertips = fingertips;
  r.palm_motion = s.WatchPalm(obs);
  s.Fill(r, s.mapper.Update(obs));
  s.have_frame = true;
  s.last_frame = frame;
  s.last_stamp_ns = stamp_ns;
  s.last_arrival_ns = common::SteadyNowNs();
  r.timings.map_us = MicrosSince(t0) - r.timings.ik_us;
  r.timings.total_us = MicrosSince(t0);
  return r;
}

vision::StereoResult Pipeline::Track(const vision::StereoFrame& frame) {
  return impl_->tracker.Process(frame);
}

void Pipeline::RestartTracking() { impl_->tracker.ResetTracks(); }

FrameResult Pipeline::Process(const vision::StereoFrame& frame) {
  const auto t0 = Clock::now();
  vision::StereoResult tracked = Track(frame);
  FrameResult r = ProcessObservations(frame.index, frame.stamp_ns, tracked.fingertips);
  r.skew_ns = frame.skew_ns;
  r.left_markers = std::move(tracked.left_markers);
  r.right_markers = std::move(tracked.right_markers);
  r.left_refused = std::move(tracked.left_refused);
  r.right_refused = std::move(tracked.right_refused);
  r.vision_status = tracked.status;
  if (tracked.images_refused()) r.vision_error = std::move(tracked.reason);
  r.timings.detect_us = tracked.detect_us;
  r.timings.match_us = tracked.match_us;
  r.timings.total_us = MicrosSince(t0);
  return r;
}

FrameResult Pipeline::Tick(int64_t now_ns) {
  const Impl& s = *impl_;
  return TickAt(s.have_frame ? s.last_stamp_ns + (now_ns - s.last_arrival_ns) : 0);
}

FrameResult Pipeline::TickAt(int64_t mapper_ns) {
  Impl& s = *impl_;
  FrameResult r;
  r.from_tick = true;
  r.frame = s.last_frame;
  r.stamp_ns = mapper_ns;
  const bool was_stale = s.mapper.last().hand.stale;
  s.Fill(r, s.mapper.Tick(mapper_ns));
  // Only the tick that makes the hand stale changes the mapper's state (a re-anchor follows).
  if (r.mapping.hand.stale && !was_stale) s.journal.Add({{"op", "tick"}, {"mapper_ns", mapper_ns}});
  return r;
}

void Pipeline::StartInitialization() {
  impl_->mapper.StartInitialization();
  impl_->journal.Add({{"op", "init"}});
}
void Pipeline::EStop() {
  impl_->mapper.EStop();
  impl_->journal.Add({{"op", "estop"}});
}
void Pipeline::Resume() {
  impl_->mapper.Resume();
  impl_->journal.Add({{"op", "resume"}});
}
void Pipeline::PlayTrajectory(const mapping::JointTrajectory& trajectory) {
  impl_->mapper.Play(trajectory);
  json positions = json::array();
  for (const Eigen::VectorXd& q : trajectory.positions)
    positions.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  impl_->journal.Add({{"op", "play"}, {"positions", positions}, {"times_s", trajectory.times_s}});
}

void Pipeline::SetAsynchronousQuality(bool asynchronous) {
  impl_->grasp_monitor.SetAsynchronous(asynchronous);
}

void Pipeline::CancelTrajectory() {
  impl_->mapper.CancelPlay();
  impl_->journal.Add({{"op", "cancel_play"}});
}

void Pipeline::SetClutch(bool engaged) {
  impl_->mapper.SetClutch(engaged);
  impl_->journal.Add({{"op", "clutch"}, {"engaged", engaged}});
}
void Pipeline::Reanchor() {
  impl_->mapper.Reanchor();
  impl_->journal.Add({{"op", "reanchor"}});
}

json Pipeline::GetMapping() const {
  const Impl& s = *impl_;
  json fingers = json::object();
  const std::vector<double> k = s.mapper.k();
  for (size_t i = 0; i < s.model.fingers().size(); ++i) {
    const auto& f = s.mapper.options().fingers[i];
    const double robot = s.model.FingerLength(static_cast<int>(i));
    fingers[s.model.fingers()[i].name] = {{"k", k[i]},
                                          {"k_configured", f.k ? json(*f.k) : json(nullptr)},
                                          {"k_default", robot / f.human_length_m},
                                          {"human_length_m", f.human_length_m},
                                          {"robot_length_m", robot}};
  }
  const Eigen::Matrix3d& r = s.mapper.options().robot_from_human;
  const Eigen::Vector3d rpy = mapping::RpyFromRotation(r);
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return {{"fingers", fingers}, {"R_RH", {{"matrix", rows}, {"rpy", {rpy[0], rpy[1], rpy[2]}}}}};
}

void Pipeline::SetMapping(const json& patch) {
  if (!patch.is_object()) throw std::invalid_argument("mapping: must be an object");
  json config_patch = json::object();
  for (const auto& [key, value] : patch.items()) {
    if (key == "fingers") {
      if (!value.is_object()) throw std::invalid_argument("mapping: fingers must be an object");
      for (const auto& [name, f] : value.items()) {
        if (impl_->model.FingerIndex(name) < 0)
          throw std::invalid_argument("mapping: unknown finger '" + name + "'");
        if (!f.is_object())
          throw std::invalid_argument("mapping: fingers." + name + " must be an object");
        for (const auto& [fk, fv] : f.items()) {
          if (fk != "k" && fk != "human_length_m")
            throw std::invalid_argument("mapping: unknown key 'fingers." + name + "." + fk + "'");
        }
      }
      config_patch["fingers"] = value;
    } else if (key == "R_RH") {
      config_patch["palm"]["R_RH"] = value;
    } else {
      throw std::invalid_argument("mapping: unknown key '" + key + "'");
    }
  }
  SetConfig(config_patch);
}

json Pipeline::GetConfig() const {
  json j = ConfigToJson(impl_->config);
  j["palm"]["palm_from_camera"] = TransformToJson(impl_->palm_from_camera);
  const mapping::AutoHomeResult& chosen = impl_->mapper.auto_home();
  if (impl_->config.robot_home_auto && chosen.home.size() > 0) {
    // The pose robot.home "auto" chose at the last initialization: copy it into robot.home
    // to keep it.
    json joints = json::object();
    const urdf::HandModel& model = impl_->model;
    for (size_t v = 0; v < model.independent_joints().size(); ++v)
      joints[model.joints()[model.independent_joints()[v]].name] =
          chosen.home[static_cast<Eigen::Index>(v)];
    j["robot"]["auto_home"] = joints;
  }
  return j;
}

void Pipeline::SetConfig(const json& patch) {
  Impl& s = *impl_;
  TeleopConfig next = ApplyConfigJson(s.config, patch);
  if (!SameFingerTable(s.config, next))
    throw std::invalid_argument(
        "config: the finger table (names, tip_link, marker_edges) cannot change while running");
  const mapping::MapperOptions options = MapperOptionsFor(next, s.model);
  // Validates everything before any change. The IK is not configurable here, so the
  // probe skips building its seed table (4 x 1024 forward kinematics), the costly part.
  mapping::MapperOptions probe_options = options;
  probe_options.ik.seed_samples = 0;
  const mapping::TeleopMapper probe(s.model, probe_options);
  const mapping::MapperOptions& now = s.mapper.options();
  for (size_t i = 0; i < options.fingers.size(); ++i) {
    if (options.fingers[i].human_length_m != now.fingers[i].human_length_m)
      s.mapper.SetHumanLength(static_cast<int>(i), options.fingers[i].human_length_m);
    if (options.fingers[i].k != now.fingers[i].k)
      s.mapper.SetK(static_cast<int>(i), options.fingers[i].k);
  }
  if (options.robot_from_human != now.robot_from_human)
    s.mapper.SetRobotFromHuman(options.robot_from_human);
  s.mapper.SetFilterOptions(options.filter);
  s.mapper.SetSafetyOptions(options.safety);
  s.mapper.SetInitOptions(options.init);
  s.mapper.SetTaskAids(options.pinch_assist, options.mapped_push_axis);
  s.mapper.SetSceneOptions(options.scene);
  if (next.robot_home_auto && !s.config.robot_home_auto) {
    s.mapper.SetAutoHome(true);
  } else if (!next.robot_home_auto &&
             (next.robot_home != s.config.robot_home || s.config.robot_home_auto)) {
    s.mapper.SetHome(options.home);
  }
  s.palm_motion = mapping::PalmMotionDetector(next.palm_motion);
  if (next.locked_joints != s.config.locked_joints)
    s.mapper.SetLockedJoints(options.ik.locked_variables);
  if (next.palm_from_camera && (!s.config.palm_from_camera ||
                                !next.palm_from_camera->isApprox(*s.config.palm_from_camera))) {
    ApplyPalm(*next.palm_from_camera);
  }
  s.config = next;
  s.journal.Add({{"op", "config"}, {"patch", patch}});
}

void Pipeline::SetCalibration(const vision::StereoCalibration& calibration) {
  vision::ValidateCalibration(calibration, "calibration");
  impl_->tracker.SetCalibration(calibration);
  impl_->calibration = calibration;
  Reanchor();
}

bool Pipeline::calibrated() const { return impl_->calibration.has_value(); }

void Pipeline::SetPalmFromCamera(const Eigen::Isometry3d& palm_from_camera) {
  ApplyPalm(palm_from_camera);
  const Eigen::Matrix4d& m = palm_from_camera.matrix();
  impl_->journal.Add({{"op", "palm"}, {"matrix", std::vector<double>(m.data(), m.data() + 16)}});
}

void Pipeline::ApplyPalm(const Eigen::Isometry3d& palm_from_camera) {
  mapping::CheckRotation(palm_from_camera.linear(), "palm_from_camera rotation");
  if (!palm_from_camera.translation().allFinite())
    throw std::invalid_argument("palm_from_camera translation must be finite");
  impl_->palm_from_camera = palm_from_camera;
  impl_->config.palm_from_camera = palm_from_camera;
  impl_->mapper.Reanchor();
}

void Pipeline::SetPalmFromBoardPose(const Eigen::Isometry3d& camera_from_board) {
  SetPalmFromCamera(mapping::PalmFromBoardPose(camera_from_board));
}

const Eigen::Isometry3d& Pipeline::palm_from_camera() const { return impl_->palm_from_camera; }
const urdf::HandModel& Pipeline::model() const { return impl_->model; }
const TeleopConfig& Pipeline::config() const { return impl_->config; }
const mapping::TeleopMapper& Pipeline::mapper() const { return impl_->mapper; }
const std::shared_ptr<const grasp::HandCollision>& Pipeline::collision() const {
  return impl_->grasp_monitor.hand();
}
PipelineJournal& Pipeline::journal() { return impl_->journal; }
const PipelineJournal& Pipeline::journal() const { return impl_->journal; }

}  // namespace teleop::server::app
