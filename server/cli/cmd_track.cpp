#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <set>
#include <thread>

#include "common/data_paths.h"
#include "common/progress.h"
#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "server/app/robot_output.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/net/ws_client.h"
#include "vision/stereo_frame.h"

namespace teleop::server::cli {
namespace {

/// What the summary line reports, gathered frame by frame.
struct TrackSummary {
  int64_t frames = 0, tips = 0, tips_detected = 0, out_of_workspace = 0, limit_violations = 0;
  int64_t initialized_at = -1, press_frames = 0;
  std::set<std::string> pressed_by;
  bool pinch_closed = false;
  double min_pinch_m = std::numeric_limits<double>::infinity();
  std::string refusal;
  bool grasp_active = false;
  int64_t closure_at = -1;
  double best_epsilon = 0.0;

  void Add(const app::FrameResult& r, const urdf::HandModel& model) {
    ++frames;
    for (const auto& f : r.fingertips) {
      ++tips;
      tips_detected += f.detected ? 1 : 0;
    }
    for (const auto& f : r.mapping.fingers) out_of_workspace += f.out_of_workspace ? 1 : 0;
    // Every joint, mimic followers included, against its position and velocity limits.
    limit_violations += model.CountLimitViolations(r.mapping.positions, r.mapping.velocities);
    if (initialized_at < 0 && r.mapping.hand.initialized) initialized_at = r.frame;
    if (!r.mapping.hand.init_refusal.empty()) refusal = r.mapping.hand.init_refusal;
    const auto& scene = r.mapping.scene;
    if (scene.button.pressed) {
      ++press_frames;
      pressed_by.insert(scene.button.by);
    }
    pinch_closed = pinch_closed || scene.pinch.closed;
    if (scene.pinch.distance_m >= 0) min_pinch_m = std::min(min_pinch_m, scene.pinch.distance_m);
    grasp_active = grasp_active || r.grasp.active;
    for (const auto& q : r.grasp.quality) {
      if (q.force_closure && closure_at < 0) closure_at = r.frame;
      best_epsilon = std::max(best_epsilon, q.epsilon);
    }
  }

  std::string Text() const {
    std::string by;
    for (const auto& f : pressed_by) by += (by.empty() ? "" : ",") + f;
    char text[512];
    std::snprintf(
        text, sizeof text,
        "track: %lld frames, detection %.1f%% (%lld/%lld fingertips), initialized %s, "
        "button pressed: %s (%lld frames), pinch closed: %s (min distance %.1f mm), "
        "out-of-workspace finger-frames: %lld, joint limit violations: %lld",
        static_cast<long long>(frames), tips ? 100.0 * tips_detected / tips : 0.0,
        static_cast<long long>(tips_detected), static_cast<long long>(tips),
        initialized_at >= 0 ? ("at frame " + std::to_string(initialized_at)).c_str()
                            : ("never" + (refusal.empty() ? "" : " (" + refusal + ")")).c_str(),
        by.empty() ? "no" : ("by " + by).c_str(), static_cast<long long>(press_frames),
        pinch_closed ? "yes" : "no", std::isfinite(min_pinch_m) ? min_pinch_m * 1e3 : -1.0,
        static_cast<long long>(out_of_workspace), static_cast<long long>(limit_violations));
    std::string out = text;
    if (grasp_active) {
      out += closure_at >= 0 ? ", force closure: at frame " + std::to_string(closure_at) +
                                   " (best epsilon " + std::to_string(best_epsilon) + ")"
                             : std::string(", force closure: no");
    }
    return out;
  }
};

std::optional<vision::StereoCalibration> ChooseCalibration(const Args& args,
                                                           const vision::FrameSource& source) {
  if (args.Has("calibration")) return vision::LoadCalibration(args.Get("calibration"));
  if (auto known = source.known_calibration()) {
    std::cerr << "track: no --calibration given: using the known calibration of "
              << source.Describe() << "\n";
    return known;
  }
  std::cerr << "track: no --calibration given and " << source.Describe()
            << " has none: fingertips are detected but not triangulated\n";
  return std::nullopt;
}

/// The journal of a recording (`images:DIR` with DIR/replay.jsonl), if it can replay exactly.
std::optional<app::RecordedJournal> ExactJournal(const std::string& spec) {
  if (!spec.starts_with("images:")) return std::nullopt;
  std::optional<app::RecordedJournal> journal = app::ReadRecordedJournal(spec.substr(7));
  if (journal && !journal->header.value("exact", false)) {
    std::cerr << "track: " << spec
              << ": the recording's replay log is incomplete (the session ran longer than "
              << app::PipelineJournal::kMaxEntries
              << " journal entries before recording); initializing at frame 0\n";
    return std::nullopt;
  }
  return journal;
}

}  // namespace

int RunTrack(const std::vector<std::string>& words) {
  const Args args(words, {"source", "calibration", "hand", "config", "output", "robot"});
  const std::unique_ptr<vision::FrameSource> source =
      vision::OpenSource(args.Require("source"), false);
  const std::optional<vision::StereoCalibration> calibration = ChooseCalibration(args, *source);
  const std::optional<app::RecordedJournal> journal = ExactJournal(args.Require("source"));
  // A recording replays with the config its session started with (the journal applies later edits).
  const app::TeleopConfig config =
      args.Has("config") ? app::LoadConfigFile(args.Get("config"))
      : journal          ? ApplyConfigJson(app::DefaultConfig(), journal->header.at("config"))
                         : app::DefaultConfig();
  const std::unique_ptr<app::Pipeline> pipeline =
      app::Pipeline::Create(args.Get("hand", common::DefaultUrdfPath()), calibration, config);
  app::CheckRobotOutputJoints(config.robot_output, pipeline->model());
  const std::unique_ptr<app::RobotOutput> robot =
      args.Has("robot")
          ? app::OpenRobotOutput(args.Get("robot"), config.robot_output, net::MakeWsClient)
          : nullptr;
  size_t live = 0;
  if (journal) {
    // The session before the recording started: brings the mapper to the recorded state.
    for (const auto& entry : journal->preroll) app::ReplayJournalEntry(*pipeline, entry);
  }

  std::ofstream file;
  if (args.Has("output")) {
    file.open(args.Get("output"));
    if (!file) throw std::runtime_error("cannot write '" + args.Get("output") + "'");
  }
  std::ostream& out = args.Has("output") ? static_cast<std::ostream&>(file) : std::cout;

  TrackSummary summary;
  // On a terminal only, and not when the JSON lines go to that terminal too.
  common::Progress progress(
      "track", source->frame_count(), "frames", std::cerr,
      common::StderrIsTerminal() && (args.Has("output") || !common::StdoutIsTerminal()));
  vision::StereoFrame frame;
  int failures_in_a_row = 0;
  for (;;) {
    const vision::FrameStatus status = source->Next(frame);
    if (status == vision::FrameStatus::kEnd) break;
    if (status == vision::FrameStatus::kNotReady) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    if (status == vision::FrameStatus::kFailed) {
      progress.ClearLine();
      std::cerr << "track: " << source->Describe() << ": " << source->last_error() << "\n";
      if (++failures_in_a_row >= 50)
        throw std::runtime_error(source->Describe() + " keeps failing; stopped");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    failures_in_a_row = 0;
    if (summary.frames == 0) {
      if (calibration) vision::CheckImageSize(*calibration, frame.left.size());
      // headless: the operator is assumed still at the start (a recording's journal says when
      // instead)
      if (!journal) pipeline->StartInitialization();
    }
    while (journal && live < journal->live.size() && journal->live[live].first <= summary.frames) {
      app::ReplayJournalEntry(*pipeline, journal->live[live++].second);
    }
    const app::FrameResult result = pipeline->Process(frame);
    out << app::TrackLine(result).dump() << "\n";
    if (robot) robot->Send(app::CommandFrom(result));
    summary.Add(result, pipeline->model());
    progress.Step();
  }
  progress.Finish();
  out.flush();
  if (!out) throw std::runtime_error("writing the track output failed");
  std::cerr << summary.Text() << "\n";
  if (robot)
    std::cerr << "track: robot " << robot->Describe() << ": " << robot->sent() << " sent, "
              << robot->errors() << " errors\n";
  return 0;
}

}  // namespace teleop::server::cli
