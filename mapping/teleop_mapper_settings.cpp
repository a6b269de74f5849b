// TeleopMapper's operator commands (e-stop, clutch, play) and its settings changed while
// running; the frame-by-frame mapping is in teleop_mapper.cpp.
#include <stdexcept>

#include "mapping/palm_frame.h"
#include "mapping/teleop_mapper.h"  // the class these members belong to

namespace teleop::mapping {

void TeleopMapper::StartInitialization() { initializer_.Start(); }

void TeleopMapper::EStop() {
  estop_ = true;
  player_.reset();  // frozen now; after resume the operator's hand drives again
}

void TeleopMapper::Play(const JointTrajectory& trajectory) {
  if (!initialized_) throw std::invalid_argument("the hand is not initialized");
  player_.emplace(trajectory, commanded_);
  play_elapsed_s_ = 0.0;
  homing_ = false;
}

void TeleopMapper::CancelPlay() {
  if (!player_) return;
  player_.reset();
  Reanchor();
}

void TeleopMapper::Resume() {
  if (estop_) Reanchor();
  estop_ = false;
}

void TeleopMapper::SetClutch(bool engaged) {
  if (clutch_ && !engaged) Reanchor();
  clutch_ = engaged;
}

void TeleopMapper::Reanchor() {
  for (auto& t : tracks_) t.anchored = false;
}

void TeleopMapper::SetK(int finger, std::optional<double> k) {
  if (finger < 0 || finger >= static_cast<int>(tracks_.size()))
    throw std::invalid_argument("SetK: finger index out of range");
  if (k && !(*k > 0))
    throw std::invalid_argument("fingers." + model_.fingers()[finger].name + ".k must be > 0");
  options_.fingers[finger].k = k;
  tracks_[finger].anchored = false;
}

void TeleopMapper::SetHumanLength(int finger, double length_m) {
  if (finger < 0 || finger >= static_cast<int>(tracks_.size()))
    throw std::invalid_argument("SetHumanLength: finger index out of range");
  if (!(length_m > 0))
    throw std::invalid_argument("fingers." + model_.fingers()[finger].name +
                                ".human_length_m must be > 0");
  options_.fingers[finger].human_length_m = length_m;
  tracks_[finger].anchored = false;
}

void TeleopMapper::SetRobotFromHuman(const Eigen::Matrix3d& rotation) {
  CheckRotation(rotation, "R_RH");
  options_.robot_from_human = rotation;
  scene_ = Scene(model_, PlacedScene(options_.scene), options_.home);
  Reanchor();
}

void TeleopMapper::SetFilterOptions(const FilterOptions& options) {
  options_.filter = options;
  for (auto& f : filters_) f.set_options(options);
}

void TeleopMapper::SetSafetyOptions(const SafetyOptions& options) {
  limiter_ = JointLimiter(model_, options);
  options_.safety = options;
}

void TeleopMapper::SetInitOptions(const InitOptions& options) {
  initializer_.set_options(options);
  options_.init = options;
}

void TeleopMapper::SetSceneOptions(const SceneOptions& options) {
  scene_ = Scene(model_, PlacedScene(options), options_.home);
  options_.scene = options;
  ResetPinchAssist();  // the pinch fingers may have changed
}

void TeleopMapper::SetLockedJoints(const std::vector<int>& variables) {
  IkOptions options = options_.ik;
  options.locked_variables = variables;
  ik_ = HandIk(model_, options);
  options_.ik = std::move(options);
  ResetPinchAssist();
  Reanchor();
}

void TeleopMapper::SetAutoHome(bool enabled) {
  options_.auto_home = enabled;
  scene_ = Scene(model_, PlacedScene(options_.scene), options_.home);
  ResetPinchAssist();
}

void TeleopMapper::SetTaskAids(bool pinch_assist, bool mapped_push_axis) {
  options_.pinch_assist = pinch_assist;
  options_.mapped_push_axis = mapped_push_axis;
  scene_ = Scene(model_, PlacedScene(options_.scene), options_.home);
  ResetPinchAssist();
}

void TeleopMapper::ResetPinchAssist() {
  const int a = model_.FingerIndex(options_.scene.pinch.finger_a);
  const int b = model_.FingerIndex(options_.scene.pinch.finger_b);
  pinch_assist_.reset();
  if ((options_.auto_home || options_.pinch_assist) && a >= 0 && b >= 0 && a != b)
    pinch_assist_.emplace(model_, a, b, options_.ik, options_.auto_home_options.pinch_gap_m);
}

}  // namespace teleop::mapping
