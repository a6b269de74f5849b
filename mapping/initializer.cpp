#include "mapping/initializer.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace teleop::mapping {
namespace {

void CheckOptions(const InitOptions& options) {
  if (options.frames < 1) throw std::invalid_argument("init.frames must be at least 1");
  if (!(options.max_spread_m > 0.0)) throw std::invalid_argument("init.max_spread_m must be > 0");
}

}  // namespace

Initializer::Initializer(std::vector<std::string> finger_names, InitOptions options)
    : names_(std::move(finger_names)), options_(options) {
  CheckOptions(options_);
}

void Initializer::set_options(const InitOptions& options) {
  CheckOptions(options);
  options_ = options;
}

void Initializer::Start() {
  phase_ = InitPhase::kCollecting;
  samples_.assign(names_.size(), {});
  collected_ = 0;
  mean_.clear();
  refusal_.clear();
}

void Initializer::Cancel() {
  phase_ = InitPhase::kIdle;
  samples_.clear();
  collected_ = 0;
}

double Initializer::progress() const {
  if (phase_ == InitPhase::kDone) return 1.0;
  if (phase_ != InitPhase::kCollecting) return 0.0;
  return static_cast<double>(collected_) / options_.frames;
}

void Initializer::Feed(const std::vector<TipSample>& tips) {
  if (phase_ != InitPhase::kCollecting) return;
  for (size_t i = 0; i < names_.size(); ++i) {
    const bool optional = i < optional_.size() && optional_[i];
    if (!optional && (i >= tips.size() || !tips[i].detected)) {
      phase_ = InitPhase::kRefused;
      refusal_ = "finger missing: " + names_[i];
      return;
    }
  }
  for (size_t i = 0; i < names_.size(); ++i) {
    if (i < tips.size() && tips[i].detected) samples_[i].push_back(tips[i].position_m);
  }
  if (++collected_ >= options_.frames) Finish();
}

void Initializer::Finish() {
  mean_.assign(names_.size(), Eigen::Vector3d::Zero());
  double worst_m = 0.0;
  size_t worst_finger = 0;
  for (size_t i = 0; i < names_.size(); ++i) {
    if (samples_[i].empty()) continue;  // an optional finger that was not seen
    for (const auto& p : samples_[i]) mean_[i] += p;
    mean_[i] /= static_cast<double>(samples_[i].size());
    for (const auto& p : samples_[i]) {
      const double d = (p - mean_[i]).norm();
      if (d > worst_m) {
        worst_m = d;
        worst_finger = i;
      }
    }
  }
  if (worst_m > options_.max_spread_m) {
    char text[160];
    std::snprintf(text, sizeof text, "hand moving: %s moved %.1f mm (limit %.1f mm)",
                  names_[worst_finger].c_str(), worst_m * 1e3, options_.max_spread_m * 1e3);
    phase_ = InitPhase::kRefused;
    refusal_ = text;
    mean_.clear();
    return;
  }
  phase_ = InitPhase::kDone;
}

}  // namespace teleop::mapping
