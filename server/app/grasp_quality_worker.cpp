#include "server/app/grasp_quality_worker.h"

#include "server/app/grasp_monitor.h"

namespace teleop::server::app {

GraspQualityWorker::GraspQualityWorker() : thread_([this] { Run(); }) {}

GraspQualityWorker::~GraspQualityWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void GraspQualityWorker::Submit(int64_t sequence,
                                std::shared_ptr<const mapping::SceneGeometry> geometry,
                                std::vector<grasp::HandContact> contacts) {
  {
    std::lock_guard lock(mutex_);
    pending_ = Job{sequence, std::move(geometry), std::move(contacts), Clock::now()};
  }
  changed_.notify_all();
}

std::optional<GraspQualityWorker::Result> GraspQualityWorker::Latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

bool GraspQualityWorker::WaitFor(int64_t sequence, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return latest_ && latest_->sequence >= sequence; });
}

void GraspQualityWorker::Run() {
  std::unique_lock lock(mutex_);
  while (true) {
    changed_.wait(lock, [this] { return stop_ || pending_.has_value(); });
    if (stop_) return;
    Job job = std::move(*pending_);
    pending_.reset();
    lock.unlock();
    const auto t0 = Clock::now();
    Result result;
    result.sequence = job.sequence;
    for (size_t o = 0; o < job.geometry->objects.size(); ++o)
      result.quality.push_back(
          ObjectQuality(job.geometry->objects[o], job.contacts, static_cast<int>(o)));
    const auto done = Clock::now();
    result.compute_us = std::chrono::duration<double, std::micro>(done - t0).count();
    result.latency_us = std::chrono::duration<double, std::micro>(done - job.submitted).count();
    result.geometry = std::move(job.geometry);
    lock.lock();
    latest_ = std::move(result);
    changed_.notify_all();
  }
}

}  // namespace teleop::server::app
