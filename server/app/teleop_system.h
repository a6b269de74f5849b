#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/data_paths.h"
#include "server/api/controller.h"
#include "server/api/publisher.h"
#include "server/app/command_queue.h"
#include "server/app/frame_publisher.h"
#include "server/app/grasp_library.h"
#include "server/app/mcap_recording.h"
#include "server/app/pipeline.h"
#include "server/app/recorder.h"
#include "server/app/recording_publisher.h"
#include "server/app/robot_output.h"
#include "server/app/source_supervisor.h"
#include "vision/calibration.h"
#include "vision/stereo_frame.h"

namespace teleop::server::app {

/// What `serve` runs (DESIGN.md §5).
struct SystemOptions {
  std::string source = "synthetic:demo";  ///< frame source spec (loops)
  std::string calibration_path;  ///< --calibration: loaded if it exists; calibration.save target
  std::string urdf_path = common::DefaultUrdfPath();  ///< --hand
  std::string config_path;                            ///< --config (JSON), empty: defaults
  std::string record_dir;                             ///< --record: record from the first frame
  bool record_mcap = false;  ///< with record_dir: also DIR/recording.mcap (McapRecording)
  std::string robot_spec;    ///< --robot udp:HOST:PORT | foxglove:URL/TOPIC | rosbridge:URL/TOPIC
  WsLinkFactory ws_link_factory;  ///< the network side's WebSocket client (foxglove:, rosbridge:)
  std::string grasps_dir = DefaultGraspsDir().string();  ///< --grasps: the saved grasps
  bool auto_init = true;  ///< start initialization on the first calibrated frame (as `track`)
  std::chrono::milliseconds call_timeout{2000};    ///< service wait before 503
  std::chrono::milliseconds solve_timeout{60000};  ///< calibration.solve wait before 503
  std::chrono::milliseconds stale_after{100};      ///< no frame this long: Pipeline::Tick
  double camera_rate_hz = 10.0;  ///< JPEG camera frames per second (subscribers only)
  int camera_width_px = 640;     ///< JPEG width
  /// A source failing this long is reopened; the wait doubles after each failed reopen
  /// up to max_reopen_backoff and resets once frames flow again.
  std::chrono::milliseconds reopen_backoff{500};
  std::chrono::milliseconds max_reopen_backoff{5000};
  /// Test seam: runs inside each frame's processing (after the pipeline, before
  /// publishing); an exception from it is counted as a frame error like any other.
  std::function<void(const vision::StereoFrame&)> frame_hook;
};

/// What `serve` runs: the frame loop on its own thread. Each frame: the source supervisor
/// gives the next frame, the pipeline turns it into a joint state, the frame publisher puts
/// it on the network, the recorder and the robot output take it. Service calls
/// (Controller) are queued to the loop's thread (CommandQueue), so the network never
/// blocks the frame loop and the pipeline needs no locks.
class TeleopSystem : public Controller {
 public:
  /// Opens the source, config, calibration, URDF and robot output; throws
  /// std::runtime_error / std::invalid_argument with a clear message on bad input.
  TeleopSystem(SystemOptions options, Publisher& publisher);
  ~TeleopSystem() override;
  TeleopSystem(const TeleopSystem&) = delete;
  TeleopSystem& operator=(const TeleopSystem&) = delete;

  /// Starts the pipeline thread.
  void Start();
  /// Stops and joins it. Idempotent.
  void Stop();

  ServiceResult Call(const std::string& name, const nlohmann::json& args) override;
  std::string RobotUrdfPath() const override { return options_.urdf_path; }
  /// Frames processed so far (any thread).
  int64_t frames() const { return frames_.load(); }
  /// Frames whose processing threw (logged, counted, skipped), any thread.
  int64_t frame_errors() const { return frame_errors_.load(); }
  /// The services Execute has a handler for, sorted (each should be in server/api/services.h).
  static std::vector<std::string> HandledServices();

 private:
  void Loop();
  /// Runs the handler of service `name` (ServiceHandlers, teleop_system_services.cpp).
  ServiceResult Execute(const std::string& name, const nlohmann::json& args);
  /// The service handlers, one static function per table entry (a nested class: private access).
  struct ServiceHandlers;
  ServiceResult SetSource(const nlohmann::json& args);
  /// config.save {"path"?}: the config in force as JSON, written atomically.
  ServiceResult SaveConfig(const nlohmann::json& args);
  /// The grasp library's services (teleop_system_grasps.cpp): grasps.save {"name"},
  /// grasps.list, grasps.get {"id"}, grasps.delete {"id"}.
  ServiceResult SaveGrasp(const nlohmann::json& args);
  ServiceResult ListGrasps() const;
  ServiceResult GetGrasp(const nlohmann::json& args) const;
  ServiceResult DeleteGrasp(const nlohmann::json& args);
  /// grasps.trajectory {"id"} (execute false) and grasps.execute {"id"} (true): the grasp's
  /// trajectory from the current command, and with `execute` it plays on the robot.
  ServiceResult PlanGrasp(const nlohmann::json& args, bool execute);
  /// grasps.cancel: stops a playing grasp where it is (re-anchored).
  ServiceResult CancelGrasp();
  void OnFrame(vision::StereoFrame& frame);
  /// Runs `step` (one frame's work, a tick, stats); an exception is logged and counted.
  template <class Step>
  void Guarded(const char* what, Step&& step);
  /// Starts the recorder and its replay log (the journal so far), and with `mcap` the MCAP
  /// file DIR/recording.mcap. Throws std::runtime_error (nothing started).
  void StartRecording(const std::string& dir, bool mcap);
  /// Recorder::Json plus "mcap": McapRecording::Json of the last MCAP file (null if none).
  nlohmann::json RecordJson() const;
  /// Makes `calibration` the one in use (pipeline first: if it refuses, nothing changes),
  /// from `origin` ("source", "uploaded", "solved"), and records it if recording.
  void UseCalibration(vision::StereoCalibration calibration, std::string origin);
  /// Saves the calibration in use as the recording's DIR/stereo.yml (so it replays alone).
  void RecordCalibration();
  void StopRecording();
  /// The /status "source" object: {"spec","state","error","reopens","frame_errors"}.
  nlohmann::json SourceJson() const;
  void PublishResult(const FrameResult& result);
  nlohmann::json CalibrationJson() const;
  nlohmann::json StatsJson() const;
  nlohmann::json StateJson() const;

  SystemOptions options_;
  SourceSupervisor source_;
  std::string calibration_origin_;  ///< "file", "source", "uploaded", "solved" or ""
  std::optional<vision::StereoCalibration> calibration_;
  std::unique_ptr<Pipeline> pipeline_;
  RecordingPublisher tee_;  ///< the network's publisher, and the MCAP file while recording
  FramePublisher publisher_;
  vision::StereoCalibrator calibrator_;
  Recorder recorder_;
  std::unique_ptr<McapRecording> mcap_;  ///< the last MCAP file (closed once stopped)
  std::unique_ptr<RobotOutput> robot_;
  CommandQueue commands_;
  GraspLibrary grasps_;

  // Pipeline-thread state.
  vision::StereoFrame frame_;
  bool have_frame_ = false;
  bool init_pending_ = false;
  std::chrono::steady_clock::time_point last_frame_time_;
  std::string last_frame_error_;
  int64_t vision_errors_ = 0;
  int64_t limit_violations_ = 0;  ///< joint limit violations (followers included), every frame
  std::atomic<int64_t> frame_errors_{0};
  std::atomic<int64_t> frames_{0};

  std::mutex thread_mutex_;  ///< guards running_ and thread_ (Start/Stop from any thread)
  bool running_ = false;
  std::thread thread_;
};

}  // namespace teleop::server::app
