#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace teleop::mapping {

/// When PalmMotionDetector calls the hand moved, and when settled.
struct PalmMotionOptions {
  /// Every measured fingertip has moved at least this far along their common direction
  /// since the reference, m: the palm moved (a finger's own motion moves only that finger).
  double threshold_m = 0.015;
  /// Fewest fingertips measured both now and at the reference for a verdict.
  int min_fingers = 3;
  /// The hand is settling while the mean fingertip speed stays below this, m/s.
  double settle_speed_mps = 0.02;
  /// ... and settled once it stayed below for this long, ns.
  int64_t settle_ns = 500'000'000;
  /// Clutch (hold the robot) while the moved hand has not settled, then re-anchor on the
  /// new place; false: only warn.
  bool auto_clutch = false;
};

/// The verdict of one frame.
struct PalmMotion {
  bool moved = false;   ///< every tip translated together >= threshold_m from the reference
  bool settled = true;  ///< mean tip speed below settle_speed_mps for settle_ns
  bool clutch = false;  ///< auto_clutch and moved and not settled: hold the robot
  bool reanchor =
      false;  ///< auto_clutch and moved and settled: re-anchor now (the reference was reset)
  double shift_m = 0.0;    ///< the smallest tip displacement along the common direction, m
  double speed_mps = 0.0;  ///< mean tip speed since the previous frame, m/s
  int fingers = 0;         ///< tips measured now and at the reference
};

/// Detects whole-hand motion (the paper's mapping assumes a fixed palm): all fingertips
/// translating together beyond a threshold from where they were at initialization.
/// Positions in any fixed frame (camera or human palm), metres. Not thread-safe.
class PalmMotionDetector {
 public:
  /// Throws std::invalid_argument for a threshold or speed <= 0, min_fingers < 1 or settle_ns < 0.
  explicit PalmMotionDetector(const PalmMotionOptions& options = {});

  /// Sets the reference: the tips at initialization (finger name -> position, m).
  void Reset(const std::map<std::string, Eigen::Vector3d>& tips);
  /// True once Reset was called with at least one tip.
  bool has_reference() const { return !reference_.empty(); }
  /// One frame: the tips measured at `stamp_ns` (absent fingers are not measured).
  PalmMotion Update(int64_t stamp_ns, const std::map<std::string, Eigen::Vector3d>& tips);

  /// The options in use.
  const PalmMotionOptions& options() const { return options_; }

 private:
  PalmMotionOptions options_;
  std::map<std::string, Eigen::Vector3d> reference_, previous_;
  std::optional<int64_t> previous_ns_, slow_since_ns_;
};

}  // namespace teleop::mapping
