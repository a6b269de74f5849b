#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <numbers>
#include <vector>

#include "common/data_paths.h"
#include "grasp/hand_collision.h"
#include "grasp/link_stop.h"
#include "mapping/scene.h"
#include "server/app/grasp_monitor.h"
#include "server/bench/bench.h"
#include "urdf/hand_model.h"

namespace teleop::server::bench {
namespace {

constexpr int kFrames = 2000;

/// This thread's CPU time (µs): unlike the wall clock, it leaves out the time the thread
/// waited for a core (on a loaded machine most of a wall-clock p99).
double ThreadCpuUs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const auto index = static_cast<size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(index), values.end());
  return values[index];
}

// Wall and CPU time of one call (µs), appended to `wall` and `cpu`.
template <typename F>
void Time(F&& call, std::vector<double>& wall, std::vector<double>& cpu) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ThreadCpuUs();
  call();
  cpu.push_back(ThreadCpuUs() - cpu_start);
  wall.push_back(
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace

nlohmann::json BenchGrasp() {
  const std::string urdf_path = common::DefaultUrdfPath().string();
  const urdf::HandModel model =
      urdf::HandModel::FromFile(urdf_path, urdf::HandModel::DefaultFingers());
  // One 3 cm ball under the thumb, index and middle; the fingers curl in and out of it.
  mapping::SceneOptions options;
  mapping::ObjectOptions ball;
  ball.object.radius_m = 0.03;
  ball.offset_m = {-0.02, 0.0, -0.045};
  options.objects = {ball};
  const mapping::Scene scene(model, options);
  const mapping::Scene empty(model, mapping::SceneOptions{});
  const auto collision = grasp::HandCollision::FromFile(urdf_path, model);
  // The step after the IK: every link stopped at contact (the mapper's LinkStop), from the
  // previous frame's stopped pose toward this frame's curl pose.
  const grasp::LinkStop stop(model, collision, scene.geometry()->objects,
                             scene.geometry()->contact_margin_m);
  const grasp::LinkStop idle_stop(model, collision, {}, scene.geometry()->contact_margin_m);
  app::GraspMonitor monitor(collision, model), stopped_monitor(collision, model),
      idle(collision, model);
  // The same frames with the quality on its worker thread (as `serve` runs it): the frame
  // loop's cost, and the quality's latency from handover to result. Each frame waits for
  // its result before the next (a paced source whose frames come slower than the quality).
  app::GraspMonitor async(collision, model);
  async.SetAsynchronous(true);
  std::cerr << "bench grasp: " << kFrames
            << " frames of link stop + contacts + quality, BH4 with no object and with a ball\n";
  std::vector<double> us, cpu_us, loop_us, loop_cpu_us, latency_us, compute_us;
  std::vector<double> stop_us, stop_cpu_us, frame_us, frame_cpu_us, idle_us, idle_cpu_us;
  std::vector<double> overhead_us, overhead_cpu_us;
  us.reserve(kFrames);
  double contacts = 0.0, stopped_contacts = 0.0, poses_checked = 0.0, deepest_m = -1.0;
  int closure = 0, async_closure = 0, stopped_frames = 0;
  Eigen::VectorXd previous = model.HomePositions(), idle_previous = previous;
  for (int frame = 0; frame < kFrames; ++frame) {
    Eigen::VectorXd q = model.HomePositions();
    const double curl = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * frame / 400.0);
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const urdf::Joint& joint = model.joints()[model.independent_joints()[i]];
      q[i] = joint.lower + curl * 0.8 * (joint.upper - joint.lower);
    }
    q = model.Clamp(q);
    // No object: what the frame loop's grasp side costs when the scene is empty.
    Time(
        [&] {
          idle_previous = idle_stop.Apply(idle_previous, q).positions;
          idle.Evaluate(empty.geometry(), idle_previous);
        },
        idle_us, idle_cpu_us);
    Time([] {}, overhead_us, overhead_cpu_us);  // the clocks' own cost
    // The ball: the link stop, then contacts + quality at the stopped pose (as `track`).
    grasp::LinkStopResult stopped;
    app::GraspState at_stop;
    Time([&] { stopped = stop.Apply(previous, q); }, stop_us, stop_cpu_us);
    Time([&] { at_stop = stopped_monitor.Evaluate(scene.geometry(), stopped.positions); }, frame_us,
         frame_cpu_us);
    frame_us.back() += stop_us.back();
    frame_cpu_us.back() += stop_cpu_us.back();
    previous = stopped.positions;
    poses_checked += stopped.poses_checked;
    stopped_frames += stopped.positions != q;
    stopped_contacts += static_cast<double>(at_stop.contacts.size());
    for (const grasp::HandContact& c : at_stop.contacts) deepest_m = std::max(deepest_m, c.depth_m);
    // Contacts + quality at the curl pose itself (fingers inside the ball: the most contacts).
    app::GraspState state;
    Time([&] { state = monitor.Evaluate(scene.geometry(), q); }, us, cpu_us);
    contacts += static_cast<double>(state.contacts.size());
    closure += state.quality[0].force_closure;
    Time([&] { async.Evaluate(scene.geometry(), q); }, loop_us, loop_cpu_us);
    if (async.worker()->WaitFor(frame + 1, std::chrono::seconds(1))) {
      const auto result = async.worker()->Latest();
      latency_us.push_back(result->latency_us);
      compute_us.push_back(result->compute_us);
      async_closure += result->quality[0].force_closure;
    }
  }
  return {{"grasp_idle_us_median", Percentile(idle_us, 0.5)},
          {"grasp_idle_us_p99", Percentile(idle_us, 0.99)},
          {"grasp_idle_cpu_us_median", Percentile(idle_cpu_us, 0.5)},
          {"grasp_idle_cpu_us_p99", Percentile(idle_cpu_us, 0.99)},
          {"grasp_frame_us_median", Percentile(frame_us, 0.5)},
          {"grasp_frame_us_p99", Percentile(frame_us, 0.99)},
          {"grasp_frame_cpu_us_median", Percentile(frame_cpu_us, 0.5)},
          {"grasp_frame_cpu_us_p99", Percentile(frame_cpu_us, 0.99)},
          {"grasp_link_stop_us_median", Percentile(stop_us, 0.5)},
          {"grasp_link_stop_us_p99", Percentile(stop_us, 0.99)},
          {"grasp_link_stop_cpu_us_median", Percentile(stop_cpu_us, 0.5)},
          {"grasp_link_stop_cpu_us_p99", Percentile(stop_cpu_us, 0.99)},
          {"grasp_link_stop_poses_checked_mean", poses_checked / kFrames},
          {"grasp_link_stop_frames_stopped", stopped_frames},
          {"grasp_stopped_contacts_per_frame_mean", stopped_contacts / kFrames},
          {"grasp_stopped_contact_depth_max_m", deepest_m},
          {"grasp_timer_overhead_us_median", Percentile(overhead_us, 0.5)},
          {"grasp_timer_overhead_cpu_us_median", Percentile(overhead_cpu_us, 0.5)},
          {"grasp_contacts_quality_us_median", Percentile(us, 0.5)},
          {"grasp_contacts_quality_us_p99", Percentile(us, 0.99)},
          {"grasp_contacts_per_frame_mean", contacts / kFrames},
          {"grasp_force_closure_frames", closure},
          {"grasp_contacts_quality_cpu_us_median", Percentile(cpu_us, 0.5)},
          {"grasp_contacts_quality_cpu_us_p99", Percentile(cpu_us, 0.99)},
          {"grasp_frame_loop_us_median", Percentile(loop_us, 0.5)},
          {"grasp_frame_loop_cpu_us_median", Percentile(loop_cpu_us, 0.5)},
          {"grasp_frame_loop_cpu_us_p99", Percentile(loop_cpu_us, 0.99)},
          {"grasp_frame_loop_us_p99", Percentile(loop_us, 0.99)},
          {"grasp_quality_latency_us_median", Percentile(latency_us, 0.5)},
          {"grasp_quality_latency_us_p99", Percentile(latency_us, 0.99)},
          {"grasp_quality_compute_us_p99", Percentile(compute_us, 0.99)},
          {"grasp_async_results", latency_us.size()},
          {"grasp_async_force_closure_frames", async_closure}};
}

}  // namespace teleop::server::bench
