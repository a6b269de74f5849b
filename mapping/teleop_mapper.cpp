#include "mapping/teleop_mapper.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "mapping/palm_frame.h"

namespace teleop::mapping {
namespace {

std::vector<std::string> FingerNames(const urdf::HandModel& model) {
  std::vector<std::string> names;
  for (const auto& f : model.fingers()) names.push_back(f.name);
  return names;
}

/// `home`, or the model's HomePositions() when empty; throws if outside the limits.
Eigen::VectorXd ResolvedHome(const urdf::HandModel& model, const Eigen::VectorXd& home) {
  if (home.size() == 0) return model.HomePositions();
  const auto& independent = model.independent_joints();
  if (home.size() != static_cast<Eigen::Index>(independent.size()))
    throw std::invalid_argument("home: " + std::to_string(home.size()) + " positions for " +
                                std::to_string(independent.size()) + " independent joints");
  const std::string problem = model.LimitProblem(home);
  if (!problem.empty()) throw std::invalid_argument("home: " + problem);
  return home;
}

MapperOptions Completed(const urdf::HandModel& model, MapperOptions options) {
  const auto& fingers = model.fingers();
  for (size_t i = options.fingers.size(); i < fingers.size(); ++i) {
    options.fingers.push_back({DefaultHumanLength(fingers[i].name), std::nullopt, -1, true});
  }
  if (options.fingers.size() != fingers.size())
    throw std::invalid_argument("mapping options list more fingers than the hand model has");
  for (size_t i = 0; i < fingers.size(); ++i) {
    if (!(options.fingers[i].human_length_m > 0))
      throw std::invalid_argument("fingers." + fingers[i].name + ".human_length_m must be > 0");
    if (options.fingers[i].k && !(*options.fingers[i].k > 0))
      throw std::invalid_argument("fingers." + fingers[i].name + ".k must be > 0");
    const int follow = options.fingers[i].follow;
    if (follow >= static_cast<int>(fingers.size()) || follow == static_cast<int>(i) ||
        (follow >= 0 && (options.fingers[static_cast<size_t>(follow)].follow >= 0 ||
                         !options.fingers[static_cast<size_t>(follow)].marker)) ||
        follow < -1)
      throw std::invalid_argument("fingers." + fingers[i].name +
                                  ".follow must name another finger that has its own marker");
  }
  CheckRotation(options.robot_from_human, "R_RH");
  options.home = ResolvedHome(model, options.home);
  return options;
}

}  // namespace

double DefaultHumanLength(const std::string& finger) {
  if (finger == "thumb") return 0.060;
  if (finger == "middle") return 0.080;
  if (finger == "little" || finger == "pinky") return 0.060;
  return 0.075;
}

const char* FingerStateName(FingerState state) {
  switch (state) {
    case FingerState::kTracked:
      return "tracked";
    case FingerState::kOutOfWorkspace:
      return "out_of_workspace";
    case FingerState::kHeld:
      return "held";
    case FingerState::kLost:
      return "lost";
  }
  return "held";
}

TeleopMapper::TeleopMapper(const urdf::HandModel& model, MapperOptions options)
    : model_(model),
      options_(Completed(model, std::move(options))),
      ik_(model_, options_.ik),
      limiter_(model_, options_.safety),
      initializer_(FingerNames(model_), options_.init),
      scene_(model_, PlacedScene(options_.scene), options_.home),
      filters_(model_.fingers().size(), OneEuroFilter3(options_.filter)),
      tracks_(model_.fingers().size()) {
  for (size_t i = 0; i < model_.fingers().size(); ++i)
    robot_length_m_.push_back(model_.FingerLength(static_cast<int>(i)));
  std::vector<bool> optional;
  for (const auto& f : options_.fingers) optional.push_back(!f.marker && f.follow < 0);
  initializer_.set_optional(std::move(optional));
  ResetPinchAssist();
  commanded_ = options_.home;
  last_ = MakeOutput(0, 0.0, commanded_);
}

std::vector<double> TeleopMapper::k() const {
  std::vector<double> out;
  for (size_t i = 0; i < options_.fingers.size(); ++i) {
    const auto& f = options_.fingers[i];
    out.push_back(f.k ? *f.k : robot_length_m_[i] / f.human_length_m);
  }
  return out;
}

void TeleopMapper::SetHome(const Eigen::VectorXd& home) {
  Eigen::VectorXd resolved = ResolvedHome(model_, home);
  options_.auto_home = false;
  ResetPinchAssist();
  scene_ = Scene(model_, PlacedScene(options_.scene), resolved);
  options_.home = std::move(resolved);
  if (initialized_) {
    homing_ = true;
    Reanchor();
  }
}

void TeleopMapper::AnchorFinger(int finger, const Eigen::Vector3d& observed_h) {
  FingerTrack& t = tracks_[finger];
  t.anchor_h = observed_h;
  t.anchor_r = model_.TipInPalm(finger, model_.FullPositions(commanded_));
  t.target = t.anchor_r;
  t.anchored = true;
}

void TeleopMapper::ChooseHome() {
  const auto t0 = std::chrono::steady_clock::now();
  AutoHomeInput input;
  input.start_tips_h = initializer_.mean();
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const FingerMappingOptions& f = options_.fingers[i];
    input.observed.push_back(f.marker || f.follow >= 0);
  }
  input.k = k();
  input.robot_from_human = options_.robot_from_human;
  input.scene = PlacedScene(options_.scene);
  input.ik = options_.ik;
  input.base = options_.home;
  input.velocity_limits = limiter_.velocity_limits();
  auto_home_ = ChooseAutoHome(model_, input, options_.auto_home_options);
  options_.home = auto_home_.home;
  scene_ = Scene(model_, input.scene, options_.home);
  ResetPinchAssist();  // restarts cold from the new pose
  auto_home_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

SceneOptions TeleopMapper::PlacedScene(SceneOptions scene) const {
  // robot.home "auto": the button is pushed the way the operator's press (-z of H) is mapped.
  if ((options_.auto_home || options_.mapped_push_axis) && !scene.button.push_axis)
    scene.button.push_axis = options_.robot_from_human * -Eigen::Vector3d::UnitZ();
  return scene;
}

void TeleopMapper::FinishInitialization() {
  initialized_ = true;
  homing_ = true;
  if (options_.auto_home) ChooseHome();
  const Eigen::VectorXd home_full = model_.FullPositions(options_.home);
  for (size_t i = 0; i < tracks_.size(); ++i) {
    FingerTrack& t = tracks_[i];
    t.anchor_h = initializer_.mean()[i];
    t.anchor_r = model_.TipInPalm(static_cast<int>(i), home_full);
    t.target = t.anchor_r;
    t.anchored = true;
    filters_[i].Reset();
  }
}

void TeleopMapper::MapFingers(const std::vector<Eigen::Vector3d>& filtered,
                              const HandObservation& obs, Eigen::VectorXd& desired) {
  const std::vector<double> ratios = k();
  const auto t0 = std::chrono::steady_clock::now();
  const auto seen = [&](size_t i) { return i < obs.tips.size() && obs.tips[i].detected; };
  // A finger not seen holds: its target is where its tip is (which matters when it shares a
  // joint, e.g. a wrist, with a finger that moves). The full pose only when one is not seen.
  std::optional<Eigen::VectorXd> full;
  targets_.resize(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    FingerTrack& t = tracks_[i];
    if (!seen(i)) {
      if (!full) full = model_.FullPositions(desired);
      targets_[i] = model_.TipInPalm(static_cast<int>(i), *full);
      continue;
    }
    if (!t.anchored) AnchorFinger(static_cast<int>(i), filtered[i]);
    t.target = t.anchor_r + ratios[i] * options_.robot_from_human * (filtered[i] - t.anchor_h);
  }
  if (pinch_assist_) {
    const auto a = static_cast<size_t>(pinch_assist_->finger_a());
    const auto b = static_cast<size_t>(pinch_assist_->finger_b());
    if (seen(a) && seen(b))
      pinch_assist_->Apply(tracks_[a].anchor_h, tracks_[b].anchor_h, filtered[a], filtered[b],
                           desired, tracks_[a].target, tracks_[b].target);
  }
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!seen(i)) continue;
    FingerTrack& t = tracks_[i];
    // Objects first, its own step: the IK gets a target on the surface, never inside.
    const double tip_radius = i < options_.tip_radius_m.size() ? options_.tip_radius_m[i] : 0.0;
    const SurfaceTarget surface = scene_.ConstrainToSurface(t.target, tip_radius);
    t.squeeze_m = surface.squeeze_m;
    targets_[i] = surface.target_m;
  }
  ik_.SolveHand(targets_, desired, ik_results_);
  for (int v : options_.ik.locked_variables) desired[v] = options_.home[v];  // held at home
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!seen(i)) continue;
    FingerTrack& t = tracks_[i];
    const FingerIkResult& r = ik_results_[i];
    t.clamped = r.status == IkStatus::kClamped && r.error_m > options_.safety.workspace_tolerance_m;
    t.clamp_distance_m = t.clamped ? r.error_m : 0.0;
  }
  last_ik_us_ =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

void TeleopMapper::StopLinksAtContact(Eigen::VectorXd& desired, double dt_s) {
  const std::shared_ptr<const SceneGeometry>& geometry = scene_.geometry();
  if (!options_.collision || geometry->objects.empty()) return;
  if (link_stop_for_ != geometry) {
    link_stop_.emplace(model_, options_.collision, geometry->objects, geometry->contact_margin_m);
    link_stop_for_ = geometry;
  }
  // Checked where the limiter will take the hand, so the pose commanded is the pose checked.
  const auto reached = [&](const Eigen::VectorXd& q) { return limiter_.Step(commanded_, q, dt_s); };
  desired = link_stop_->Apply(commanded_, desired, reached).positions;
}

MapperOutput TeleopMapper::Update(const HandObservation& observed) {
  // Followers take the observation of the finger they follow; markerless fingers hold.
  HandObservation obs = observed;
  obs.tips.resize(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const FingerMappingOptions& f = options_.fingers[i];
    if (f.follow >= 0) {
      obs.tips[i] = static_cast<size_t>(f.follow) < observed.tips.size()
                        ? observed.tips[static_cast<size_t>(f.follow)]
                        : TipSample{};
    } else if (!f.marker) {
      obs.tips[i] = TipSample{};
    }
  }
  double dt_s = 0.0;
  if (have_stamp_) dt_s = std::max<int64_t>(0, obs.stamp_ns - last_stamp_ns_) * 1e-9;
  if (!have_stamp_ || obs.stamp_ns > last_stamp_ns_) last_stamp_ns_ = obs.stamp_ns;
  have_stamp_ = true;
  if (stale_) {
    stale_ = false;
    Reanchor();
  }
  std::vector<Eigen::Vector3d> filtered(tracks_.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    FingerTrack& t = tracks_[i];
    const bool seen =
        i < obs.tips.size() && obs.tips[i].detected && obs.tips[i].position_m.allFinite();
    if (seen) {
      if (!t.detected) {
        filters_[i].Reset();
        t.anchored = false;  // back after a loss: re-anchor, no jump
      }
      filtered[i] = filters_[i].Filter(obs.tips[i].position_m, obs.stamp_ns);
      t.last_seen_ns = obs.stamp_ns;
      t.seen_ever = true;
    }
    t.detected = seen;
  }
  HandObservation clean = obs;
  clean.tips.resize(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) clean.tips[i].detected = tracks_[i].detected;

  if (initializer_.phase() == InitPhase::kCollecting) {
    initializer_.Feed(clean.tips);
    if (initializer_.phase() == InitPhase::kDone) FinishInitialization();
  }
  const Eigen::VectorXd previous = commanded_;
  last_ik_us_ = 0.0;
  const bool collecting = initializer_.phase() == InitPhase::kCollecting;
  if (initialized_ && !estop_ && !collecting && player_) {
    play_elapsed_s_ += dt_s;
    commanded_ = limiter_.Step(commanded_, player_->Sample(play_elapsed_s_), dt_s);
    if (player_->Done(play_elapsed_s_) &&
        (commanded_ - player_->last()).cwiseAbs().maxCoeff() < 1e-12)
      CancelPlay();  // reached its end: the operator's hand takes over, re-anchored
  } else if (initialized_ && !estop_ && !collecting && homing_) {
    // After (re-)initialization the robot goes back to its home pose, velocity-limited.
    const Eigen::VectorXd& home = options_.home;
    commanded_ = limiter_.Step(commanded_, home, dt_s);
    if ((commanded_ - home).cwiseAbs().maxCoeff() < 1e-12) homing_ = false;
  } else if (initialized_ && !estop_ && !clutch_ && !collecting) {
    Eigen::VectorXd desired = commanded_;
    MapFingers(filtered, clean, desired);
    StopLinksAtContact(desired, dt_s);
    commanded_ = limiter_.Step(commanded_, desired, dt_s);
  }
  last_ = MakeOutput(obs.stamp_ns, dt_s, previous);
  return last_;
}

MapperOutput TeleopMapper::Tick(int64_t now_ns) {
  if (have_stamp_ &&
      now_ns - last_stamp_ns_ > static_cast<int64_t>(options_.safety.stale_timeout_s * 1e9)) {
    stale_ = true;
  }
  last_ik_us_ = 0.0;
  last_ = MakeOutput(now_ns, 0.0, commanded_);
  return last_;
}

MapperOutput TeleopMapper::MakeOutput(int64_t stamp_ns, double dt_s,
                                      const Eigen::VectorXd& previous) {
  MapperOutput out;
  out.stamp_ns = stamp_ns;
  out.positions = commanded_;
  out.velocities = Eigen::VectorXd::Zero(commanded_.size());
  if (dt_s > 0) out.velocities = (commanded_ - previous) / dt_s;
  out.ik_us = last_ik_us_;
  out.limit_violations = model_.CountLimitViolations(commanded_, out.velocities);

  HandStatus& h = out.hand;
  h.initialized = initialized_;
  h.initializing = initializer_.phase() == InitPhase::kCollecting;
  h.init_progress = initializer_.progress();
  h.init_refusal = initializer_.phase() == InitPhase::kRefused ? initializer_.refusal() : "";
  h.estop = estop_;
  h.clutch = clutch_;
  h.stale = stale_;
  h.playing = player_.has_value();
  if (estop_) {
    h.hold_reason = "e-stop";
  } else if (stale_) {
    char text[96];
    std::snprintf(text, sizeof text, "no frame for more than %.0f ms",
                  options_.safety.stale_timeout_s * 1e3);
    h.hold_reason = text;
  } else if (h.initializing) {
    h.hold_reason = "initializing";
  } else if (player_) {
    h.hold_reason = "playing a trajectory";
  } else if (initialized_ && homing_) {
    h.hold_reason = "returning home after initialization";
  } else if (!initialized_) {
    h.hold_reason =
        h.init_refusal.empty() ? "not initialized" : "not initialized: " + h.init_refusal;
  } else if (clutch_) {
    h.hold_reason = "clutch engaged";
  }
  const bool hand_holds = !h.hold_reason.empty();

  const Eigen::VectorXd full = model_.FullPositions(commanded_);
  const std::vector<double> ratios = k();
  std::vector<Eigen::Vector3d> tips;
  const int64_t lost_ns = static_cast<int64_t>(options_.safety.lost_timeout_s * 1e9);
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const FingerTrack& t = tracks_[i];
    FingerStatus s;
    s.name = model_.fingers()[i].name;
    s.detected = t.detected && !stale_;
    s.k = ratios[i];
    s.tip_in_palm = model_.TipInPalm(static_cast<int>(i), full);
    s.target_in_palm = t.anchored ? t.target : s.tip_in_palm;
    s.out_of_workspace = t.clamped && initialized_;
    s.clamp_distance_m = s.out_of_workspace ? t.clamp_distance_m : 0.0;
    s.squeeze_m = t.anchored ? t.squeeze_m : 0.0;
    if (!s.detected && (!t.seen_ever || stamp_ns - t.last_seen_ns > lost_ns)) {
      s.state = FingerState::kLost;
    } else if (!s.detected || hand_holds) {
      s.state = FingerState::kHeld;
    } else {
      s.state = s.out_of_workspace ? FingerState::kOutOfWorkspace : FingerState::kTracked;
    }
    tips.push_back(s.tip_in_palm);
    out.fingers.push_back(std::move(s));
  }
  out.scene = scene_.Evaluate(tips);
  return out;
}

}  // namespace teleop::mapping
