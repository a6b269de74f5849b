#include "server/app/histogram.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace teleop::server::app {

Histogram::Histogram(std::vector<double> upper_bounds) : upper_bounds_(std::move(upper_bounds)) {
  for (size_t i = 0; i < upper_bounds_.size(); ++i) {
    if (!std::isfinite(upper_bounds_[i]) || (i > 0 && upper_bounds_[i] <= upper_bounds_[i - 1]))
      throw std::invalid_argument("histogram: upper bounds must be finite and increasing");
  }
  counts_.assign(upper_bounds_.size() + 1, 0);
}

void Histogram::Observe(double value) {
  if (std::isnan(value)) return;
  const auto bucket = std::lower_bound(upper_bounds_.begin(), upper_bounds_.end(), value);
  ++counts_[static_cast<size_t>(bucket - upper_bounds_.begin())];
  ++count_;
  sum_ += value;
}

nlohmann::json Histogram::Json() const {
  nlohmann::json buckets = nlohmann::json::array();
  int64_t cumulative = 0;
  for (size_t i = 0; i < upper_bounds_.size(); ++i) buckets.push_back(cumulative += counts_[i]);
  return {{"le", upper_bounds_}, {"buckets", buckets}, {"count", count_}, {"sum", sum_}};
}

const std::vector<double>& StageLatencyBucketsSeconds() {
  static const std::vector<double> kBuckets = {25e-6, 50e-6, 100e-6, 250e-6, 500e-6, 1e-3,  2.5e-3,
                                               5e-3,  10e-3, 25e-3,  50e-3,  100e-3, 250e-3};
  return kBuckets;
}

const std::vector<double>& TruthErrorBucketsMeters() {
  static const std::vector<double> kBuckets = {0.1e-3, 0.2e-3, 0.5e-3, 1e-3,
                                               2e-3,   5e-3,   10e-3,  20e-3};
  return kBuckets;
}

}  // namespace teleop::server::app
