#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "grasp/grasp_quality.h"
#include "grasp/hand_collision.h"
#include "mapping/scene.h"

namespace teleop::server::app {

/// Computes grasp quality (Qhull, ObjectQuality) on its own thread, for the newest contacts
/// only: a job handed over while another waits replaces it. The frame loop hands over a
/// frame's contacts and reads the latest finished quality, so the 6-D hulls of frames with
/// many contacts never cost the frame loop. Thread-safe.
class GraspQualityWorker {
 public:
  using Clock = std::chrono::steady_clock;

  /// The quality of one frame's contacts.
  struct Result {
    int64_t sequence = 0;  ///< the job's sequence number (Submit's)
    std::shared_ptr<const mapping::SceneGeometry> geometry;  ///< the objects it is for
    std::vector<grasp::GraspQuality> quality;                ///< per object
    double compute_us = 0.0;                                 ///< time spent computing it
    double latency_us = 0.0;  ///< from Submit to the result being readable
  };

  GraspQualityWorker();
  ~GraspQualityWorker();
  GraspQualityWorker(const GraspQualityWorker&) = delete;
  GraspQualityWorker& operator=(const GraspQualityWorker&) = delete;

  /// Hands over the contacts of job `sequence` (increasing) against `geometry`.
  void Submit(int64_t sequence, std::shared_ptr<const mapping::SceneGeometry> geometry,
              std::vector<grasp::HandContact> contacts);
  /// The newest finished result, if any.
  std::optional<Result> Latest() const;
  /// Waits until the result of job `sequence` (or a later one) is readable or `timeout`
  /// passes; true if it is (tests and benchmarks).
  bool WaitFor(int64_t sequence, std::chrono::milliseconds timeout) const;

 private:
  struct Job {
    int64_t sequence = 0;
    std::shared_ptr<const mapping::SceneGeometry> geometry;
    std::vector<grasp::HandContact> contacts;
    Clock::time_point submitted;
  };
  void Run();

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::optional<Job> pending_;
  std::optional<Result> latest_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace teleop::server::app
