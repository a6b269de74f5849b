#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace teleop::mapping {

/// Options of the initialization window (the operator holds still).
struct InitOptions {
  int frames = 15;              ///< frames averaged (about 0.5 s at 30 Hz)
  double max_spread_m = 0.003;  ///< refuse if a tip strays farther than this from its mean (m)
};

/// Where an initialization stands.
enum class InitPhase { kIdle, kCollecting, kDone, kRefused };

/// One fingertip sample: detected flag and position (human palm frame, m).
struct TipSample {
  bool detected = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

/// Averages the fingertips over a window of frames and refuses, with the reason, when a
/// finger is missing or the hand moves. Asynchronous: Start(), then Feed() every frame
/// until phase() is kDone or kRefused. Restartable.
class Initializer {
 public:
  /// `finger_names` index the samples fed later. Throws std::invalid_argument if
  /// options.frames < 1 or max_spread_m <= 0.
  Initializer(std::vector<std::string> finger_names, InitOptions options = {});
  /// Marks which fingers may be missing (fingers with no marker of their own, which hold):
  /// they never refuse an initialization; indexed like finger_names (shorter: the rest
  /// required). A missing optional finger's mean() entry is zero.
  void set_optional(std::vector<bool> optional) { optional_ = std::move(optional); }

  /// Begins a new window (discards any previous result).
  void Start();
  /// Feeds one frame's samples (indexed like finger_names); ignored unless collecting.
  void Feed(const std::vector<TipSample>& tips);
  /// Abandons a running window (phase back to kIdle).
  void Cancel();

  InitPhase phase() const { return phase_; }
  /// Fraction of the window collected, 0..1.
  double progress() const;
  /// Why it was refused, e.g. "finger missing: ring" or "hand moving: index moved 4.1 mm
  /// (limit 3.0 mm)"; empty otherwise.
  const std::string& refusal() const { return refusal_; }
  /// The averaged tips r_iH(0) (human palm frame, m), valid when phase() is kDone.
  const std::vector<Eigen::Vector3d>& mean() const { return mean_; }
  const InitOptions& options() const { return options_; }
  void set_options(const InitOptions& options);

 private:
  void Finish();

  std::vector<std::string> names_;
  std::vector<bool> optional_;
  InitOptions options_;
  InitPhase phase_ = InitPhase::kIdle;
  std::vector<std::vector<Eigen::Vector3d>> samples_;
  int collected_ = 0;
  std::vector<Eigen::Vector3d> mean_;
  std::string refusal_;
};

}  // namespace teleop::mapping
