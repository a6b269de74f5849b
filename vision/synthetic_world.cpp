#include "vision/synthetic_world.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "vision/synthetic_rig.h"

namespace teleop::vision {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int64_t kIdleFrames = 90, kActionFrames = 150, kStillFrames = 45, kCycleFrames = 45;
constexpr int kBoardPoses = 20, kBoardHold = 10, kBoardMove = 5;
// Fast scenarios, at kFastFps: still (initialization), kFastCycles cycles (a tap of
// kTapFrames or a pinch of kFastPinchFrames, then still), still.
constexpr int64_t kFastStillFrames = 24, kFastCycleFrames = 24, kFastCycles = 2,
                  kFastEndFrames = 12;
constexpr double kTapFrames = 0.150 * kFastFps, kFastPinchFrames = 0.250 * kFastFps;
// palm-shift: still, the whole hand moves kPalmShiftM along +y of H, still there, back, still.
constexpr int64_t kShiftStillFrames = 45, kShiftMoveFrames = 18, kShiftHoldFrames = 30,
                  kShiftEndFrames = 15;
constexpr double kPalmShiftM = 0.040;

/// Camera-frame axes of the palm frame (columns x, y, z) and its origin.
cv::Matx33d CameraFromPalmRotation() {
  const double c = std::cos(10 * kDeg), s = std::sin(10 * kDeg);
  return cv::Matx33d(0, -1, 0,   //
                     -c, 0, -s,  //
                     s, 0, -c);
}
const cv::Vec3d kPalmOriginInCamera(0.08, 0.10, 0.50);

struct FingerRest {
  cv::Vec3d tip;     // palm frame, m
  double pitch_deg;  // nail normal tilted toward +x of H
  double roll_deg;   // nail normal tilted toward +y of H
  double spin_rad;   // polygon rotation in its plane
};

const std::map<std::string, FingerRest>& Rest() {
  static const std::map<std::string, FingerRest> rest = {
      {"thumb", {{0.055, 0.080, -0.012}, 4, 22, 0.30}},
      {"index", {{0.110, 0.028, 0.000}, 0, 3, 0.10}},
      {"middle", {{0.118, 0.000, 0.002}, 4, 0, -0.15}},
      {"ring", {{0.108, -0.028, 0.000}, 6, -6, 0.20}},
  };
  return rest;
}

// Pinch closure (palm frame, m), chosen against the BH4 URDF: with its home pose, the
// default k (thumb 0.110/0.060, index 0.113/0.075) and R_RH = identity, the mapped robot
// tips end ~12 mm apart (the mapping's pinch threshold is 15 mm) at reachable joint
// positions, while the markers stay ~20 mm apart across the view (patches 22 mm).
const cv::Vec3d kIndexPinched(0.0767, 0.0423, -0.0373);
const cv::Vec3d kThumbPinched(0.0623, 0.0555, -0.0289);
// Grasp closure (palm frame, m): thumb and index close as in the pinch, the middle curls
// beside them, so the three robot tips close around a ball placed between them.
const cv::Vec3d kMiddleGrasped(0.083, 0.0, -0.038);
constexpr int64_t kGraspStillFrames = 45, kGraspCloseFrames = 30;

/// Smooth 0 -> 1 ramp of u over [0, 1], clamped outside.
double Smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

/// Smooth 0 -> 1 -> 0 profile over [0, 1).
double Bump(double u) { return 0.5 - 0.5 * std::cos(2 * kPi * u); }

/// Activity level (0 still .. 1 full action) of frame `local` of a 150-frame action.
double ActionLevel(double local) {
  if (local < kStillFrames || local >= kStillFrames + 2 * kCycleFrames) return 0.0;
  const double in_cycle = std::fmod(local - kStillFrames, double(kCycleFrames));
  return Bump(in_cycle / kCycleFrames);
}

/// Activity level of frame `local` (at kFastFps) of a fast scenario: still, then
/// kFastCycles movements of `move_frames` each at the start of a kFastCycleFrames cycle.
double FastLevel(double local, double move_frames) {
  if (local < kFastStillFrames || local >= kFastStillFrames + kFastCycles * kFastCycleFrames)
    return 0.0;
  const double in_cycle = std::fmod(local - kFastStillFrames, double(kFastCycleFrames));
  return in_cycle < move_frames ? Bump(in_cycle / move_frames) : 0.0;
}

/// Natural tremor of one finger, palm frame, ~0.5 mm peak; smooth in time t (s).
cv::Vec3d Tremor(int finger_seed, double t) {
  static const double kFreq[3] = {1.1, 3.7, 9.3};
  static const double kAmp[3] = {0.00028, 0.00014, 0.00007};
  cv::Vec3d out(0, 0, 0);
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 3; ++k) {
      const double phase =
          std::fmod(1.7 * finger_seed + 2.3 * axis + 0.9 * k * (axis + 1), 2 * kPi);
      out[axis] += kAmp[k] * std::sin(2 * kPi * kFreq[k] * t + phase);
    }
  }
  return out;
}

enum class Action { kIdle, kPress, kPinch, kGrasp };

MarkerPose PlaceFinger(const std::string& finger, int edges, int seed, Action action, double level,
                       double t, bool fast) {
  const FingerRest& rest = Rest().at(finger);
  cv::Vec3d tip = rest.tip + Tremor(seed, t);
  double pitch = rest.pitch_deg + 2.0 * std::sin(2 * kPi * 0.4 * t + seed);
  double roll = rest.roll_deg;
  if (action == Action::kPress && finger == "index") {
    tip += level * cv::Vec3d(-0.004, 0.0, -kButtonPressDepthM);
    pitch += 18.0 * level;
  } else if (action == Action::kPinch && finger == "index" && fast) {
    // At speed the index goes straight for the thumb (a smooth, minimum-jerk-like path).
    tip += level * (kIndexPinched - rest.tip);
    pitch += 22.0 * level;
  } else if (action == Action::kPinch && finger == "index") {
    // The index first swings toward the thumb (abduction), then curls down and back, so
    // the robot index leaves the virtual button (under its home tip) before sinking.
    const cv::Vec3d delta = kIndexPinched - rest.tip;
    const double sideways = Smoothstep(level / 0.4), curl = Smoothstep((level - 0.35) / 0.65);
    tip += cv::Vec3d(curl * delta[0], sideways * delta[1], curl * delta[2]);
    pitch += 22.0 * level;
  } else if (action == Action::kPinch && finger == "thumb") {
    tip += level * (kThumbPinched - rest.tip);
    roll -= 8.0 * level;
  } else if (action == Action::kGrasp && finger != "ring") {
    const cv::Vec3d closed = finger == "thumb"   ? kThumbPinched
                             : finger == "index" ? kIndexPinched
                                                 : kMiddleGrasped;
    tip += level * (closed - rest.tip);
    pitch += 20.0 * level;
  }
  const double p = pitch * kDeg, r = roll * kDeg;
  const cv::Vec3d normal_palm(std::sin(p) * std::cos(r), std::sin(r), std::cos(p) * std::cos(r));
  const cv::Matx33d rot = CameraFromPalmRotation();
  MarkerPose pose;
  pose.finger = finger;
  pose.edges = edges;
  pose.center_m = rot * tip + kPalmOriginInCamera;
  pose.normal = cv::normalize(rot * normal_palm);
  const cv::Vec3d x_cam = rot * cv::Vec3d(1, 0, 0);
  const cv::Vec3d up = cv::normalize(x_cam - x_cam.dot(pose.normal) * pose.normal);
  const double spin = rest.spin_rad + 0.05 * std::sin(2 * kPi * 0.3 * t + seed);
  pose.up = std::cos(spin) * up + std::sin(spin) * pose.normal.cross(up);
  return pose;
}

/// The hand of `action` at frame `local` of its scenario (fractional: an instant between
/// frames), `t` seconds into the play. `fast`: the fast scenarios' timing (kFastFps).
SyntheticScene HandScene(Action action, double local, double t,
                         const std::vector<FingerMarker>& markers, bool fast = false) {
  SyntheticScene scene;
  double level = action == Action::kIdle ? 0.0 : ActionLevel(local);
  if (action == Action::kGrasp) {
    level = Smoothstep((local - kGraspStillFrames) / kGraspCloseFrames);
  }
  if (fast) level = FastLevel(local, action == Action::kPress ? kTapFrames : kFastPinchFrames);
  int seed = 0;
  for (const FingerMarker& m : markers) {
    ++seed;
    if (Rest().count(m.finger) == 0) continue;
    scene.markers.push_back(PlaceFinger(m.finger, m.edges, seed, action, level, t, fast));
  }
  return scene;
}

/// Displacement of the whole hand along +y of H at frame `local` of palm-shift, m.
double PalmShiftAt(int64_t local) {
  const double f = static_cast<double>(local);
  const double out_start = kShiftStillFrames,
               back_start = out_start + kShiftMoveFrames + kShiftHoldFrames;
  if (f < back_start) return kPalmShiftM * Smoothstep((f - out_start) / kShiftMoveFrames);
  return kPalmShiftM * (1.0 - Smoothstep((f - back_start) / kShiftMoveFrames));
}

SyntheticBoardPose Interpolate(const SyntheticBoardPose& a, const SyntheticBoardPose& b, double u) {
  cv::Mat rel_vec;
  cv::Rodrigues(cv::Mat(b.rotation * a.rotation.t()), rel_vec);
  cv::Mat rel;
  cv::Rodrigues(rel_vec * u, rel);
  return {cv::Matx33d(rel) * a.rotation, (1 - u) * a.translation + u * b.translation};
}

}  // namespace

Eigen::Isometry3d SyntheticPalmFromCamera() {
  const cv::Matx33d rot = CameraFromPalmRotation();
  Eigen::Isometry3d camera_from_palm = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera_from_palm.linear()(r, c) = rot(r, c);
    camera_from_palm.translation()(r) = kPalmOriginInCamera[r];
  }
  return camera_from_palm.inverse();
}

std::vector<std::string> SyntheticScenarioNames() {
  return {"idle", "button-press", "pinch",      "grasp",     "calibration",
          "demo", "fast-tap",     "fast-pinch", "palm-shift"};
}

void CheckSyntheticScenario(const std::string& scenario) {
  std::string list;
  for (const std::string& name : SyntheticScenarioNames()) {
    if (name == scenario) return;
    list += (list.empty() ? "" : ", ") + name;
  }
  throw std::invalid_argument("unknown scenario '" + scenario + "'; scenarios: " + list);
}

int64_t SyntheticScenarioFrames(const std::string& scenario) {
  CheckSyntheticScenario(scenario);
  if (scenario == "idle") return kIdleFrames;
  if (scenario == "calibration") return kBoardPoses * (kBoardHold + kBoardMove);
  if (scenario == "demo") return kIdleFrames + 2 * kActionFrames;
  if (IsFastScenario(scenario))
    return kFastStillFrames + kFastCycles * kFastCycleFrames + kFastEndFrames;
  if (scenario == "palm-shift")
    return kShiftStillFrames + 2 * kShiftMoveFrames + kShiftHoldFrames + kShiftEndFrames;
  return kActionFrames;
}

bool IsFastScenario(const std::string& scenario) {
  return scenario == "fast-tap" || scenario == "fast-pinch";
}

double SyntheticScenarioFps(const std::string& scenario) {
  CheckSyntheticScenario(scenario);
  return IsFastScenario(scenario) ? kFastFps : kSyntheticFps;
}

SyntheticScene SyntheticSceneAtTime(const std::string& scenario, double t_s, cv::Size image_size,
                                    const std::vector<FingerMarker>& markers) {
  const double fps = SyntheticScenarioFps(scenario);
  const double frame = t_s * fps;
  const int64_t whole = static_cast<int64_t>(std::floor(frame));
  if (frame == static_cast<double>(whole) || !IsFastScenario(scenario))
    return SyntheticSceneAt(scenario, whole, image_size, markers);
  const double length = static_cast<double>(SyntheticScenarioFrames(scenario));
  const double local = frame - length * std::floor(frame / length);
  return HandScene(scenario == "fast-tap" ? Action::kPress : Action::kPinch, local, t_s, markers,
                   true);
}

int64_t SyntheticBoardFrame(int pose) { return pose * (kBoardHold + kBoardMove) + kBoardHold / 2; }

SyntheticScene SyntheticSceneAt(const std::string& scenario, int64_t index, cv::Size image_size,
                                const std::vector<FingerMarker>& markers) {
  const int64_t length = SyntheticScenarioFrames(scenario);
  const int64_t local = ((index % length) + length) % length;
  if (scenario == "calibration") {
    static std::mutex mutex;
    static std::map<std::pair<int, int>, std::vector<SyntheticBoardPose>> cache;
    std::vector<SyntheticBoardPose> poses;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto& cached = cache[{image_size.width, image_size.height}];
      if (cached.empty()) cached = SyntheticBoardPoses(image_size);
      poses = cached;
    }
    const int64_t k = local / (kBoardHold + kBoardMove),
                  in_pose = local % (kBoardHold + kBoardMove);
    SyntheticScene scene;
    if (in_pose < kBoardHold || k + 1 >= kBoardPoses) {
      scene.board = poses[k];
    } else {
      scene.board = Interpolate(poses[k], poses[k + 1],
                                static_cast<double>(in_pose - kBoardHold + 1) / (kBoardMove + 1));
    }
    return scene;
  }
  const double t = index / SyntheticScenarioFps(scenario);
  const auto at = [&](Action action, int64_t frame) {
    return HandScene(action, static_cast<double>(frame), t, markers);
  };
  if (scenario == "idle") return at(Action::kIdle, local);
  if (scenario == "button-press") return at(Action::kPress, local);
  if (scenario == "pinch") return at(Action::kPinch, local);
  if (scenario == "grasp") return at(Action::kGrasp, local);
  if (scenario == "palm-shift") {
    SyntheticScene scene = at(Action::kIdle, local);
    const cv::Vec3d shift = CameraFromPalmRotation() * cv::Vec3d(0.0, PalmShiftAt(local), 0.0);
    for (MarkerPose& marker : scene.markers) marker.center_m += shift;
    return scene;
  }
  if (IsFastScenario(scenario)) {
    return HandScene(scenario == "fast-tap" ? Action::kPress : Action::kPinch,
                     static_cast<double>(local), t, markers, true);
  }
  // demo: idle, button-press, pinch.
  if (local < kIdleFrames) return at(Action::kIdle, local);
  if (local < kIdleFrames + kActionFrames) return at(Action::kPress, local - kIdleFrames);
  return at(Action::kPinch, local - kIdleFrames - kActionFrames);
}

}  // namespace teleop::vision
