#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vision/fingertip.h"

namespace teleop::vision {

/// The synthetic operator's human palm frame H as a rigid camera -> palm transform
/// (p_palm = palm_from_camera * p_camera, metres). It is the default palm frame of a
/// synthetic session. Axes, like the BH4 URDF palm frame (urdf/bh4.urdf), right hand:
///   x along the fingers (wrist -> finger bases): in the camera, up in the image (-y)
///     and leaning 10 deg away from the cameras;
///   y toward the thumb: in the camera, -x (left in the image);
///   z out of the back of the hand: toward the cameras (camera -z, tilted 10 deg up).
/// Origin: centre of the palm, at camera (0.08, 0.10, 0.50) m. The cameras see the back
/// of the hand; the markers sit on the nails. So R_RH = identity maps human to robot
/// palm axes, and a press (index moving along -z of H) moves the robot tip along -z of R.
Eigen::Isometry3d SyntheticPalmFromCamera();

/// One fingertip marker in 3D: a flat disc, its centre = the true fingertip position.
struct MarkerPose {
  std::string finger;
  int edges = 0;
  cv::Vec3d center_m;  ///< disc centre, camera frame, m
  cv::Vec3d normal;    ///< unit normal of the disc, pointing toward the cameras
  cv::Vec3d up;        ///< unit in-plane direction of the polygon's first vertex
};

/// Marker geometry (metres): black regular polygon on a white round patch.
struct MarkerGeometry {
  double polygon_circumradius_m = 0.0075;  ///< 15 mm across its vertices
  double patch_diameter_m = 0.022;         ///< white round patch
};

/// A chessboard pose: board -> camera. Board frame: origin at the first inner corner,
/// x along the 9 corner columns, y along the 6 rows, z into the board (away from camera).
struct SyntheticBoardPose {
  cv::Matx33d rotation;   ///< camera_from_board rotation
  cv::Vec3d translation;  ///< camera_from_board translation, m
};

/// What the synthetic cameras see at one instant.
struct SyntheticScene {
  std::vector<MarkerPose> markers;          ///< empty in the calibration scenario
  std::optional<SyntheticBoardPose> board;  ///< set in the calibration scenario
};

/// Scenario names: idle, button-press, pinch, grasp, calibration, demo, fast-tap, fast-pinch,
/// palm-shift.
std::vector<std::string> SyntheticScenarioNames();

/// Frame rate of the fast scenarios, Hz.
constexpr double kFastFps = 60.0;
/// Whether `scenario` is a fast one (fast-tap, fast-pinch: normal human speed, kFastFps).
bool IsFastScenario(const std::string& scenario);
/// A scenario's frame rate, Hz: kFastFps for the fast ones, else kSyntheticFps. Throws
/// std::invalid_argument listing the scenarios.
double SyntheticScenarioFps(const std::string& scenario);

/// Frames of one play of a scenario at kSyntheticFps: idle 90 (3 s), button-press 150
/// (1.5 s still, then two 1.5 s presses of the index 25 mm along -z of H, 0.5 s still),
/// pinch 150 (1.5 s still, two 1.5 s thumb-index closures, 0.5 s still), grasp 150 (1.5 s
/// still, thumb, index and middle close in 1 s and hold), calibration 300
/// (20 board poses, each held 10 frames then 5 frames moving to the next), demo 390
/// (idle, button-press, pinch), fast-tap and fast-pinch 84 at kFastFps (0.4 s still, two
/// 0.4 s cycles, 0.2 s still; fast-tap: each cycle starts with the index pressing 25 mm
/// along -z of H and back in 150 ms, ~0.5 m/s at its fastest; fast-pinch: with the thumb
/// and the index closing straight and back in 250 ms, the index at up to ~0.65 m/s),
/// palm-shift 126 (1.5 s still, the whole hand moving 40 mm along +y of H in 0.6 s, 1 s
/// still there, 0.6 s back, 0.5 s still: the palm_motion warning's case).
/// Throws std::invalid_argument listing the scenarios.
int64_t SyntheticScenarioFrames(const std::string& scenario);

/// Throws std::invalid_argument, listing the scenarios, if `scenario` is not one.
void CheckSyntheticScenario(const std::string& scenario);

/// Palm-frame fingertip rest positions of the synthetic hand (m): index (0.110,0.028,0),
/// middle (0.118,0,0.002), ring (0.108,-0.028,0), thumb (0.055,0.080,-0.012).
/// Pinch: the index swings toward the thumb, then curls (to (0.0767,0.0423,-0.0373)),
/// and the thumb comes across (to (0.0623,0.0555,-0.0289)); at full closure their marker
/// centres (on the nails) are kPinchClosedDistanceM apart, which the BH4 mapping (home
/// pose, default k, R_RH = I) turns into robot tips ~12 mm apart, the robot index clear
/// of the virtual button under its home tip.
constexpr double kPinchClosedDistanceM = 0.02134;
/// Button press depth of the index fingertip along -z of H, m.
constexpr double kButtonPressDepthM = 0.025;

/// The scene of frame `index` of `scenario` (index wraps modulo its length) for a rig of
/// `image_size`, with `markers` (finger <-> edge count) placed on the fingers they name
/// (unknown finger names are skipped). Deterministic.
SyntheticScene SyntheticSceneAt(const std::string& scenario, int64_t index,
                                cv::Size image_size = {1280, 720},
                                const std::vector<FingerMarker>& markers = DefaultFingerMarkers());

/// The scene `t_s` seconds into `scenario` (its frame rate; wraps like SyntheticSceneAt,
/// which it equals at whole frames): the instants within one exposure, or of a later
/// camera. Between frames only the fast scenarios move (the others hold their frame).
SyntheticScene SyntheticSceneAtTime(
    const std::string& scenario, double t_s, cv::Size image_size = {1280, 720},
    const std::vector<FingerMarker>& markers = DefaultFingerMarkers());

/// The 20 board poses of the calibration scenario for a rig of `image_size`: distance
/// 0.4-0.8 m, tilts up to ~35 deg, spread over the image, the whole board (with its
/// one-square white margin) inside both images. Deterministic.
std::vector<SyntheticBoardPose> SyntheticBoardPoses(cv::Size image_size);

/// Index (in the calibration scenario) of the frame where board pose `pose` is held.
int64_t SyntheticBoardFrame(int pose);

}  // namespace teleop::vision
