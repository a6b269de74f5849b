#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace teleop::mapping {

/// Parameters of the One Euro filter (Casiez et al. 2012): an adaptive low-pass whose
/// cutoff rises with speed, so still hands are smoothed and fast moves lag little.
struct FilterOptions {
  bool enabled = true;        ///< false: positions pass through unchanged
  double min_cutoff_hz = 1.0; ///< cutoff at rest, Hz (lower: less jitter, more lag)
  double beta = 20.0;         ///< cutoff increase per m/s of speed (higher: less lag when moving)
  double d_cutoff_hz = 1.0;   ///< cutoff of the speed estimate, Hz
};

/// One Euro filter on a 3D position (m), timed by capture stamps (ns).
class OneEuroFilter3 {
 public:
  explicit OneEuroFilter3(FilterOptions options = {}) : options_(options) {}

  /// Filters `position_m` observed at `stamp_ns`; the first sample after Reset passes through.
  /// A stamp not after the previous one returns the previous output.
  Eigen::Vector3d Filter(const Eigen::Vector3d& position_m, int64_t stamp_ns);
  /// Forgets the history (the next sample passes through).
  void Reset() { initialized_ = false; }
  /// Replaces the parameters; keeps the history.
  void set_options(const FilterOptions& options) { options_ = options; }
  const FilterOptions& options() const { return options_; }

 private:
  FilterOptions options_;
  bool initialized_ = false;
  int64_t last_stamp_ns_ = 0;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dx_ = Eigen::Vector3d::Zero();
};

}  // namespace teleop::mapping
