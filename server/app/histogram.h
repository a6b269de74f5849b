#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace teleop::server::app {

/// A cumulative histogram as Prometheus exposes one: per upper bound the number of
/// observations at or below it, plus their count and sum, since it was made.
class Histogram {
 public:
  /// `upper_bounds`: finite and strictly increasing (+Inf is implied). Throws
  /// std::invalid_argument otherwise.
  explicit Histogram(std::vector<double> upper_bounds);

  /// Counts `value` (NaN is ignored).
  void Observe(double value);
  /// {"le":[upper bounds],"buckets":[observations <= each bound],"count","sum"}.
  nlohmann::json Json() const;
  int64_t count() const { return count_; }

 private:
  std::vector<double> upper_bounds_;
  std::vector<int64_t> counts_;  // per bucket, not cumulative; the last one is +Inf
  int64_t count_ = 0;
  double sum_ = 0.0;
};

/// Upper bounds for a stage latency, seconds: 25 µs to 250 ms (a frame stage takes
/// tenths of a millisecond to tens of milliseconds).
const std::vector<double>& StageLatencyBucketsSeconds();
/// Upper bounds for a 3D fingertip error, metres: 0.1 mm to 20 mm.
const std::vector<double>& TruthErrorBucketsMeters();

}  // namespace teleop::server::app
