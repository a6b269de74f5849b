#include "server/app/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "vision/stereo_frame.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

std::unique_ptr<Pipeline> Bh4Pipeline(
    std::optional<vision::StereoCalibration> calibration = std::nullopt) {
  return Pipeline::Create(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", std::move(calibration),
                          DefaultConfig());
}

/// The synthetic operator's rest fingertips in the camera frame.
std::vector<vision::FingertipObservation> RestTips(double index_dz_palm = 0.0) {
  const Eigen::Isometry3d camera_from_palm = vision::SyntheticPalmFromCamera().inverse();
  const std::vector<std::pair<std::string, Eigen::Vector3d>> rest = {
      {"thumb", {0.055, 0.080, -0.012}},
      {"index", {0.110, 0.028, index_dz_palm}},
      {"middle", {0.118, 0.0, 0.002}},
      {"ring", {0.108, -0.028, 0.0}}};
  std::vector<vision::FingertipObservation> tips;
  int edges = 3;
  for (const auto& [name, p] : rest) {
    vision::FingertipObservation o;
    o.finger = name;
    o.edges = edges++;
    o.detected = true;
    const Eigen::Vector3d c = camera_from_palm * p;
    o.position_m = {c.x(), c.y(), c.z()};
    tips.push_back(o);
  }
  return tips;
}

TEST(PipelineSynthetic, TracksRealRenderedFramesAndInitializes) {
  auto source = vision::OpenSource("synthetic:button-press", false);
  auto pipeline = Bh4Pipeline(source->known_calibration());
  pipeline->StartInitialization();
  vision::StereoFrame frame;
  FrameResult r;
  double worst_mm = 0;
  for (int i = 0; i < 16 && source->Next(frame) == vision::FrameStatus::kFrame; ++i) {
    r = pipeline->Process(frame);
    ASSERT_TRUE(r.vision_error.empty()) << r.vision_error;
    ASSERT_EQ(r.fingertips.size(), 4u);
    for (const auto& f : r.fingertips) {
      ASSERT_TRUE(f.detected) << f.finger << " frame " << i;
      const auto& t = frame.truth->at(f.finger);
      const double e =
          std::hypot(f.position_m[0] - t[0], f.position_m[1] - t[1], f.position_m[2] - t[2]);
      worst_mm = std::max(worst_mm, e * 1e3);
    }
  }
  EXPECT_LT(worst_mm, 2.0);
  EXPECT_TRUE(r.calibrated);
  EXPECT_TRUE(r.mapping.hand.initialized) << r.mapping.hand.init_refusal;
  EXPECT_GE(r.left_markers.size(), 4u);
  const json markers = MarkersMsg(r, FingerMarkers(pipeline->config()));
  EXPECT_EQ(markers["matched"].size(), 4u);
  EXPECT_FALSE(markers["left"][0]["finger"].is_null());
  EXPECT_EQ(markers["left"][0]["centroid"].size(), 2u);
  EXPECT_TRUE(markers["refused"]["left"].is_array());
  // A refusal: where and why, for the page's overlay.
  r.right_refused.push_back({{12.5, 40.0}, vision::MarkerRefusal::kOccluded});
  const json refused = MarkersMsg(r, FingerMarkers(pipeline->config()))["refused"]["right"];
  ASSERT_EQ(refused.size(), r.right_refused.size());
  EXPECT_EQ(refused.back()["centre_px"], json({12.5, 40.0}));
  EXPECT_EQ(refused.back()["reason"], "occluded");
}

TEST(PipelineSynthetic, WrongImageSizeIsAValueNotAThrow) {
  auto pipeline = Bh4Pipeline(vision::SyntheticRigCalibration({640, 480}));
  vision::StereoFrame frame;
  frame.left = cv::Mat(720, 1280, CV_8UC1, cv::Scalar(255));
  frame.right = frame.left.clone();
  FrameResult r;
  EXPECT_NO_THROW(r = pipeline->Process(frame));
  EXPECT_NE(r.vision_error.find("calibration is for 640x480"), std::string::npos) << r.vision_error;
  EXPECT_EQ(r.vision_status, vision::StereoStatus::kWrongSize);
  for (const auto& f : r.fingertips) EXPECT_FALSE(f.detected);
}

TEST(PipelineSynthetic, TrackIsTheVisionStepOfProcessAndChangesNoMapperState) {
  auto source = vision::OpenSource("synthetic:pinch", false);
  auto pipeline = Bh4Pipeline(source->known_calibration());
  vision::StereoFrame frame;
  ASSERT_EQ(source->Next(frame), vision::FrameStatus::kFrame);
  const size_t entries = pipeline->journal().lines().size();
  const vision::StereoResult tracked = pipeline->Track(frame);
  EXPECT_EQ(pipeline->journal().lines().size(), entries);
  ASSERT_TRUE(tracked.ok()) << tracked.reason;
  EXPECT_GT(tracked.detect_us, 0.0);
  const FrameResult r = pipeline->Process(frame);
  EXPECT_EQ(pipeline->journal().lines().size(), entries + 1);
  EXPECT_EQ(r.vision_status, vision::StereoStatus::kOk);
  ASSERT_EQ(r.fingertips.size(), tracked.fingertips.size());
  for (size_t i = 0; i < r.fingertips.size(); ++i) {
    EXPECT_TRUE(r.fingertips[i].detected) << r.fingertips[i].finger;
    EXPECT_EQ(r.fingertips[i].position_m, tracked.fingertips[i].position_m)
        << r.fingertips[i].finger;
  }
  EXPECT_EQ(r.left_markers.size(), tracked.left_markers.size());
}

// serve searches tracking windows; a recording starting mid-run restarts the tracking, so
// its replay (a new Pipeline from the recording's first frame) sees the same fingertips.
TEST(PipelineSynthetic, ARestartedTrackingSeesWhatANewPipelineSees) {
  const vision::SyntheticSource source("pinch", false, {640, 480});
  auto live = Bh4Pipeline(source.known_calibration());
  auto replay = Bh4Pipeline(source.known_calibration());
  auto unrestarted = Bh4Pipeline(source.known_calibration());
  constexpr int kStart = 8, kEnd = 24;
  vision::StereoFrame frame;
  double unrestarted_worst_m = 0.0;
  for (int i = 0; i <= kEnd; ++i) {
    source.Render(i, frame);
    if (i == kStart) live->RestartTracking();
    const vision::StereoResult a = live->Track(frame);
    const vision::StereoResult c = unrestarted->Track(frame);
    if (i < kStart) continue;
    const vision::StereoResult b = replay->Track(frame);
    ASSERT_EQ(a.fingertips.size(), b.fingertips.size());
    for (size_t f = 0; f < a.fingertips.size(); ++f) {
      EXPECT_TRUE(a.fingertips[f].detected) << "frame " << i << " " << a.fingertips[f].finger;
      EXPECT_EQ(a.fingertips[f].detected, b.fingertips[f].detected) << "frame " << i;
      EXPECT_EQ(a.fingertips[f].position_m, b.fingertips[f].position_m)
          << "frame " << i << " " << a.fingertips[f].finger;
      for (int k = 0; k < 3; ++k) {
        unrestarted_worst_m =
            std::max(unrestarted_worst_m,
                     std::abs(c.fingertips[f].position_m[k] - b.fingertips[f].position_m[k]));
      }
    }
  }
  // The windows are in use: without the restart the same frames give (slightly) other
  // fingertips, since a window's local levels are not the whole image's.
  EXPECT_GT(unrestarted_worst_m, 0.0);
  std::printf("without the restart: up to %.3g um off\n", 1e6 * unrestarted_worst_m);
}

TEST(PipelineSynthetic, UncalibratedFramesDetectMarkersAndTriangulateNothing) {
  auto source = vision::OpenSource("synthetic:idle", false);
  auto pipeline = Bh4Pipeline();
  vision::StereoFrame frame;
  ASSERT_EQ(source->Next(frame), vision::FrameStatus::kFrame);
  const FrameResult r = pipeline->Process(frame);
  EXPECT_FALSE(r.calibrated);
  EXPECT_EQ(r.vision_status, vision::StereoStatus::kNotCalibrated);
  EXPECT_TRUE(r.vision_error.empty()) << r.vision_error;  // not an image failure
  EXPECT_GE(r.left_markers.size(), 4u);
  ASSERT_EQ(r.fingertips.size(), 4u);
  for (const auto& f : r.fingertips) EXPECT_FALSE(f.detected) << f.finger;
  pipeline->SetCalibration(*source->known_calibration());
  EXPECT_EQ(pipeline->Process(frame).vision_status, vision::StereoStatus::kOk);
}

TEST(PipelineJson, TrackLineHasTheDesignShape) {
  auto pipeline = Bh4Pipeline();
  auto tips = RestTips();
  tips[3].detected = false;
  const json line = TrackLine(pipeline->ProcessObservations(7, 1'500'000'000, tips));
  EXPECT_EQ(line["frame"], 7);
  EXPECT_EQ(line["stamp_ns"], 1500000000);
  ASSERT_EQ(line["fingertips"].size(), 4u);
  EXPECT_EQ(line["fingertips"][1]["finger"], "index");
  EXPECT_EQ(line["fingertips"][1]["position_m"].size(), 3u);
  EXPECT_FALSE(line["fingertips"][3]["detected"]);
  EXPECT_FALSE(line["fingertips"][3].contains("position_m"));
  const auto& names = line["joint_state"]["name"];
  ASSERT_EQ(names.size(), pipeline->model().independent_joints().size());
  EXPECT_EQ(names[0], pipeline->model().joints()[pipeline->model().independent_joints()[0]].name);
  EXPECT_EQ(line["joint_state"]["position"].size(), names.size());
  EXPECT_FALSE(line["status"]["initialized"]);
  EXPECT_FALSE(line["status"]["calibrated"]);
  EXPECT_EQ(line["status"]["fingers"][3]["state"], "lost");
  EXPECT_FALSE(line["scene"]["button"]["pressed"]);
  EXPECT_TRUE(line["scene"]["button"]["by"].is_null());
  EXPECT_TRUE(line["scene"]["pinch"]["distance_m"].is_number());
  EXPECT_FALSE(line["scene"].contains("geometry"));  // the track line keeps its design shape
}

TEST(PipelineJson, SceneMessageCarriesTheGeometryTheMapperTestsAgainst) {
  TeleopConfig config = DefaultConfig();
  config.robot_home = {{"index_proximal", 0.6}, {"index_middle", 0.5}};
  auto pipeline =
      Pipeline::Create(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", std::nullopt, config);
  const json msg =
      SceneMsg(pipeline->ProcessObservations(0, 1'000'000'000, RestTips()).mapping.scene);
  const mapping::ButtonGeometry& button = pipeline->mapper().scene().button();
  const json& g = msg.at("geometry");
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_DOUBLE_EQ(g["button"]["top_center_m"][axis], button.top_center_m[axis]);
    EXPECT_DOUBLE_EQ(g["button"]["push_axis"][axis], button.push_axis[axis]);
  }
  EXPECT_DOUBLE_EQ(g["button"]["half_width_m"], 0.015);
  EXPECT_DOUBLE_EQ(g["button"]["travel_m"], 0.008);
  EXPECT_DOUBLE_EQ(g["button"]["threshold_m"], 0.005);
  EXPECT_EQ(g["button"]["placed_for"], "index");
  EXPECT_EQ(g["pinch"]["fingers"], json::array({"thumb", "index"}));
  EXPECT_DOUBLE_EQ(g["pinch"]["threshold_m"], 0.015);
  const json& names = g["home"]["name"];
  ASSERT_EQ(names.size(), pipeline->model().independent_joints().size());
  const Eigen::VectorXd urdf_home = pipeline->model().HomePositions();
  for (size_t i = 0; i < names.size(); ++i) {
    double expected = urdf_home[static_cast<Eigen::Index>(i)];
    const auto configured = config.robot_home.find(names[i].get<std::string>());
    if (configured != config.robot_home.end()) expected = configured->second;
    EXPECT_DOUBLE_EQ(g["home"]["position"][i], expected) << names[i];
  }
  // A live change of the start pose re-places the button; the next message says so.
  pipeline->SetConfig(
      json::parse(R"({"robot":{"home":{"index_proximal":0.0,"index_middle":0.0}}})"));
  const json moved = SceneMsg(pipeline->Tick(2'000'000'000).mapping.scene);
  const auto& before = g["button"]["top_center_m"];
  const auto& after = moved["geometry"]["button"]["top_center_m"];
  EXPECT_GT(std::hypot(after[0].get<double>() - before[0].get<double>(),
                       after[1].get<double>() - before[1].get<double>(),
                       after[2].get<double>() - before[2].get<double>()),
            0.01);
  EXPECT_TRUE(SceneMsg(mapping::SceneState{})["geometry"].is_null());
}

TEST(PipelineJson, JointStatesStampAndMimicJoints) {
  auto pipeline = Bh4Pipeline();
  const FrameResult r = pipeline->ProcessObservations(0, 3'250'000'000, RestTips());
  const json msg = JointStatesMsg(r);
  EXPECT_EQ(msg["header"]["stamp"]["sec"], 3);
  EXPECT_EQ(msg["header"]["stamp"]["nanosec"], 250000000);
  EXPECT_EQ(msg["velocity"].size(), msg["name"].size());
  const json full = JointStatesMsg(r, true);
  EXPECT_EQ(full["name"].size(), msg["name"].size() + 4);  // one mimic distal joint per finger
  EXPECT_EQ(full["name"].back(), "ring_distal");
  EXPECT_EQ(msg["header"]["frame_id"], "palm");  // bh4.urdf's root link
  EXPECT_EQ(full["velocity"].size(), full["name"].size());
  EXPECT_TRUE(full["effort"].is_array());
  // The mimic rule of bh4.urdf: <f>_distal = 0.8 x <f>_middle, for velocities too.
  const auto index_of = [&full](const std::string& name) {
    const auto& names = full["name"];
    return static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const FrameResult refilled = pipeline->ProcessObservations(1, 3'260'000'000, RestTips());
  EXPECT_EQ(refilled.mimic_velocities.size(),
            static_cast<Eigen::Index>(r.mimic_joint_names.size()));
  const json moved = JointStatesMsg(refilled, true);
  EXPECT_NEAR(moved["velocity"][index_of("ring_distal")].get<double>(),
              0.8 * moved["velocity"][index_of("ring_middle")].get<double>(), 1e-12);
  const JointCommand c = CommandFrom(r);
  EXPECT_EQ(c.stamp_ns, 3'250'000'000);
  EXPECT_EQ(c.name.size(), c.position.size());
}

TEST(PipelineJson, RosShapesFromAHandMadeResult) {
  FrameResult r;
  r.stamp_ns = 3'250'000'000;
  r.root_link = "hand_root";
  r.joint_names = {"a", "b"};
  r.mapping.positions = Eigen::Vector2d(0.1, 0.2);
  r.mapping.velocities = Eigen::Vector2d(1.0, 2.0);
  r.mimic_joint_names = {"c"};
  r.mimic_positions = Eigen::VectorXd::Constant(1, 0.16);
  r.mimic_velocities = Eigen::VectorXd::Constant(1, 1.6);
  const int64_t offset = 1'700'000'000'000'000'000;
  const json js = JointStatesMsg(r, true, offset);
  EXPECT_EQ(js["header"]["stamp"]["sec"], 1'700'000'003);
  EXPECT_EQ(js["header"]["stamp"]["nanosec"], 250'000'000);
  EXPECT_EQ(js["header"]["frame_id"], "hand_root");
  EXPECT_EQ(js["name"], json({"a", "b", "c"}));
  EXPECT_EQ(js["velocity"], json({1.0, 2.0, 1.6}));
  EXPECT_EQ(js["effort"], json::array());
  // /tf: a link a quarter turn about z, 1 cm along x from the root.
  r.link_names = {"hand_root", "tip"};
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.translate(Eigen::Vector3d(0.01, 0, 0))
      .rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  r.link_poses = {Eigen::Isometry3d::Identity(), tip};
  const json tf = TfMsg(r, offset);
  ASSERT_EQ(tf["transforms"].size(), 1u);
  const json& one = tf["transforms"][0];
  EXPECT_EQ(one["header"]["frame_id"], "hand_root");
  EXPECT_EQ(one["child_frame_id"], "tip");
  EXPECT_DOUBLE_EQ(one["transform"]["translation"]["x"].get<double>(), 0.01);
  EXPECT_NEAR(one["transform"]["rotation"]["z"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(one["transform"]["rotation"]["w"].get<double>(), std::sqrt(0.5), 1e-12);
  // Not initialized: the markers are cleared (DELETEALL).
  EXPECT_EQ(FingertipMarkersMsg(r, offset)["markers"][0]["action"], 3);
}

TEST(PipelineJson, Base64MatchesRfc4648) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\xd8\x00", 3)), "/9gA");
  const json image = CompressedImageMsg("foo", 5, "cam");
  EXPECT_EQ(image["data"], "Zm9v");
  EXPECT_EQ(image["format"], "jpeg");
  EXPECT_EQ(image["header"]["frame_id"], "cam");
}

TEST(PipelineControl, MappingEditsAndRejections) {
  auto pipeline = Bh4Pipeline();
  pipeline->SetMapping(json::parse(R"({"fingers":{"index":{"k":2.5}},"R_RH":{"rpy":[0,0,0.1]}})"));
  const json m = pipeline->GetMapping();
  EXPECT_DOUBLE_EQ(m["fingers"]["index"]["k"].get<double>(), 2.5);
  EXPECT_NEAR(m["R_RH"]["rpy"][2].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(m["fingers"]["thumb"]["k"].get<double>(), pipeline->model().FingerLength(0) / 0.060,
              1e-12);
  EXPECT_THROW(pipeline->SetMapping(json::parse(R"({"fingers":{"index":{"k":-1}}})")),
               std::invalid_argument);
  EXPECT_THROW(pipeline->SetMapping(json::parse(R"({"fingers":{"pinky":{"k":1}}})")),
               std::invalid_argument);
  EXPECT_THROW(pipeline->SetMapping(json::parse(R"({"fingers":{"index":{"tip_link":"x"}}})")),
               std::invalid_argument);
  EXPECT_THROW(pipeline->SetMapping(json::parse(R"({"gain":1})")), std::invalid_argument);
  EXPECT_DOUBLE_EQ(pipeline->GetMapping()["fingers"]["index"]["k"].get<double>(), 2.5);
  pipeline->SetMapping(json::parse(R"({"fingers":{"index":{"k":null}}})"));
  EXPECT_NEAR(pipeline->GetMapping()["fingers"]["index"]["k"].get<double>(),
              pipeline->model().FingerLength(1) / 0.075, 1e-12);
}

TEST(PipelineControl, ConfigLiveEditsAndFingerTableIsFixed) {
  auto pipeline = Bh4Pipeline();
  pipeline->SetConfig(json::parse(R"({"filter":{"beta":3},"safety":{"lost_timeout_s":1.0}})"));
  EXPECT_DOUBLE_EQ(pipeline->GetConfig()["filter"]["beta"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(pipeline->mapper().options().safety.lost_timeout_s, 1.0);
  EXPECT_THROW(pipeline->SetConfig(json::parse(R"({"fingers":{"index":{"tip_link":"palm"}}})")),
               std::invalid_argument);
  EXPECT_THROW(pipeline->SetConfig(json::parse(R"({"scene":{"button":{"finger":"nope"}}})")),
               std::invalid_argument);
  EXPECT_EQ(pipeline->config().scene.button.finger, "index");
}

// robot.home "auto" set while running: the next initialization chooses the pose, GET config
// reports it as robot.auto_home, and putting that back as robot.home keeps it.
TEST(PipelineControl, AutoHomeIsReportedAndCanBeKept) {
  auto pipeline = Bh4Pipeline();
  pipeline->SetConfig(json::parse(R"({"robot":{"home":"auto"}})"));
  EXPECT_EQ(pipeline->GetConfig()["robot"]["home"], "auto");
  EXPECT_FALSE(pipeline->GetConfig()["robot"].contains("auto_home"));
  pipeline->StartInitialization();
  FrameResult r;
  for (int64_t frame = 0; frame < 16; ++frame)
    r = pipeline->ProcessObservations(frame, frame * 33'333'333, RestTips());
  ASSERT_TRUE(r.mapping.hand.initialized);
  const json chosen = pipeline->GetConfig()["robot"]["auto_home"];
  const urdf::HandModel& model = pipeline->model();
  ASSERT_EQ(chosen.size(), model.independent_joints().size());
  Eigen::VectorXd home(static_cast<Eigen::Index>(chosen.size()));
  for (const auto& [name, q] : chosen.items()) {
    const urdf::Joint& joint = model.joints()[model.JointIndex(name)];
    EXPECT_GE(q.get<double>(), joint.lower) << name;
    EXPECT_LE(q.get<double>(), joint.upper) << name;
    home[joint.independent_index] = q.get<double>();
  }
  EXPECT_TRUE(home.isApprox(pipeline->mapper().options().home, 1e-12));
  EXPECT_GT((home - model.HomePositions()).norm(), 0.1);  // not the URDF home
  // GET shows the aids "auto" uses; putting the whole report back with the pose keeps them.
  json report = pipeline->GetConfig();
  EXPECT_EQ(report["scene"]["pinch"]["assist"], true);
  EXPECT_EQ(report["scene"]["button"]["push_axis"], "mapped");
  const Eigen::Vector3d axis = pipeline->mapper().scene().button().push_axis;
  report["robot"]["home"] = chosen;
  report["robot"].erase("auto_home");
  pipeline->SetConfig(report);
  EXPECT_FALSE(pipeline->mapper().options().auto_home);
  EXPECT_TRUE(pipeline->mapper().options().home.isApprox(home, 1e-12));
  EXPECT_TRUE(pipeline->mapper().options().pinch_assist);
  EXPECT_LT((pipeline->mapper().scene().button().push_axis - axis).norm(), 1e-12);
}

TEST(PipelineControl, InitEstopClutchAndStaleThroughThePipeline) {
  auto pipeline = Bh4Pipeline();
  pipeline->StartInitialization();
  FrameResult r;
  int64_t frame = 0;
  auto next = [&](double dz) {
    FrameResult out = pipeline->ProcessObservations(frame, frame * 33'333'333, RestTips(dz));
    ++frame;
    return out;
  };
  for (int i = 0; i < 15; ++i) next(0.0);
  r = next(0.0);
  EXPECT_TRUE(r.mapping.hand.initialized);
  pipeline->EStop();
  for (int i = 0; i < 5; ++i) next(-0.01 * i);
  r = next(-0.05);
  EXPECT_TRUE(StatusMsg(r)["estop"]);
  EXPECT_EQ(StatusMsg(r)["hold_reason"], "e-stop");
  pipeline->Resume();
  pipeline->SetClutch(true);
  r = next(-0.05);
  EXPECT_TRUE(StatusMsg(r)["clutch"]);
  pipeline->SetClutch(false);
  // No frame for 200 ms (steady clock): the hand holds and says why.
  const int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
  const FrameResult tick = pipeline->Tick(now + 200'000'000);
  EXPECT_TRUE(tick.from_tick);
  EXPECT_TRUE(StatusMsg(tick)["stale"]);
  EXPECT_NE(StatusMsg(tick)["hold_reason"].get<std::string>().find("no frame"), std::string::npos);
  EXPECT_TRUE(tick.mapping.positions.isApprox(r.mapping.positions));
}

TEST(PipelineControl, PalmFrameFromTheBoardPose) {
  auto pipeline = Bh4Pipeline();
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.translation() = Eigen::Vector3d(0.05, 0.0, 0.6);
  pipeline->SetPalmFromBoardPose(camera_from_board);
  EXPECT_NEAR((pipeline->palm_from_camera() * Eigen::Vector3d(0.05, 0.0, 0.6)).norm(), 0.0, 1e-12);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  EXPECT_THROW(pipeline->SetPalmFromCamera(bad), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::app

namespace teleop::server::app {
namespace {

/// Index fingertip in the palm frame, every frame of a synthetic scenario (detected by the
/// real vision pipeline), with its stamps.
void IndexTrack(const std::string& scenario, std::vector<Eigen::Vector3d>* raw,
                std::vector<int64_t>* stamps) {
  auto source = vision::OpenSource("synthetic:" + scenario, false);
  auto pipeline = Bh4Pipeline(source->known_calibration());
  const Eigen::Isometry3d palm_from_camera = vision::SyntheticPalmFromCamera();
  vision::StereoFrame frame;
  while (source->Next(frame) == vision::FrameStatus::kFrame) {
    const FrameResult r = pipeline->Process(frame);
    const auto& f = r.fingertips[1];
    ASSERT_TRUE(f.detected);
    raw->push_back(palm_from_camera *
                   Eigen::Vector3d(f.position_m[0], f.position_m[1], f.position_m[2]));
    stamps->push_back(frame.stamp_ns);
  }
}

double StdMm(const std::vector<Eigen::Vector3d>& p, size_t from) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = from; i < p.size(); ++i) mean += p[i];
  mean /= static_cast<double>(p.size() - from);
  double sq = 0;
  for (size_t i = from; i < p.size(); ++i) sq += (p[i] - mean).squaredNorm();
  return std::sqrt(sq / static_cast<double>(p.size() - from)) * 1e3;
}

// Not a timing assertion: measures what the default One Euro filter removes and adds on the
// synthetic source (printed for the report) and checks that it smooths at all.
TEST(PipelineFilter, JitterRemovedAndLagAddedOnTheSyntheticSource) {
  std::vector<Eigen::Vector3d> idle, press;
  std::vector<int64_t> idle_ns, press_ns;
  IndexTrack("idle", &idle, &idle_ns);
  IndexTrack("button-press", &press, &press_ns);
  mapping::OneEuroFilter3 filter;
  std::vector<Eigen::Vector3d> idle_f, press_f;
  for (size_t i = 0; i < idle.size(); ++i) idle_f.push_back(filter.Filter(idle[i], idle_ns[i]));
  filter.Reset();
  for (size_t i = 0; i < press.size(); ++i) press_f.push_back(filter.Filter(press[i], press_ns[i]));
  const double before = StdMm(idle, 15), after = StdMm(idle_f, 15);
  // Lag: the shift (frames) that best aligns the filtered press with the raw one.
  int best_shift = 0;
  double best = 1e300, max_err_mm = 0;
  for (int s = 0; s <= 10; ++s) {
    double sq = 0;
    for (size_t i = 50; i < press.size(); ++i)
      sq += (press_f[i] - press[i - static_cast<size_t>(s)]).squaredNorm();
    if (sq < best) {
      best = sq;
      best_shift = s;
    }
  }
  for (size_t i = 0; i < press.size(); ++i)
    max_err_mm = std::max(max_err_mm, (press_f[i] - press[i]).norm() * 1e3);
  std::printf(
      "filter on synthetic idle: index jitter std %.4f mm raw -> %.4f mm filtered; "
      "button-press: lag %d frames (%.1f ms), max |filtered - raw| %.2f mm\n",
      before, after, best_shift, best_shift * 1000.0 / 30.0, max_err_mm);
  EXPECT_LT(after, before);
}

}  // namespace
}  // namespace teleop::server::app
