#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "urdf/hand_model.h"

namespace teleop::test {

using nlohmann::json;

/// One `track` run: exit code, JSONL lines and stderr.
struct TrackRun {
  int exit_code = -1;
  std::vector<json> lines;
  std::string summary;
};

/// Runs `bh4-teleop track` with `extra` arguments; reads its JSONL and stderr.
inline TrackRun Track(const std::string& name, const std::string& extra) {
  // The process id keeps two tests of one name (in different files, run at once by ctest -j)
  // off each other's files.
  const std::string base =
      ::testing::TempDir() + "track_" + name + "_" + std::to_string(::getpid());
  const std::string out = base + ".jsonl", err = base + ".err";
  const std::string cmd =
      std::string(TELEOP_BINARY) + " track " + extra + " --output " + out + " 2> " + err;
  TrackRun run;
  run.exit_code = std::system(cmd.c_str());
  std::ifstream in(out);
  for (std::string line; std::getline(in, line);) run.lines.push_back(json::parse(line));
  std::ifstream e(err);
  run.summary.assign(std::istreambuf_iterator<char>(e), {});
  std::remove(out.c_str());
  std::remove(err.c_str());
  return run;
}

/// Checks every line's joint state against the URDF limits; returns the count checked.
inline size_t CheckLimits(const TrackRun& run, const teleop::urdf::HandModel& model) {
  size_t checked = 0;
  for (const auto& line : run.lines) {
    const auto& names = line.at("joint_state").at("name");
    const auto& position = line.at("joint_state").at("position");
    EXPECT_EQ(names.size(), model.independent_joints().size());
    for (size_t i = 0; i < names.size(); ++i) {
      const auto& joint = model.joints()[model.JointIndex(names[i])];
      const double q = position[i].get<double>();
      EXPECT_GE(q, joint.lower) << joint.name << " frame " << line["frame"];
      EXPECT_LE(q, joint.upper) << joint.name << " frame " << line["frame"];
      ++checked;
    }
  }
  return checked;
}

/// True if some frame has the button pressed by `finger`.
inline bool PressedBy(const TrackRun& run, const std::string& finger) {
  for (const auto& line : run.lines) {
    const auto& b = line.at("scene").at("button");
    if (b.at("pressed").get<bool>() && b.at("by") == finger) return true;
  }
  return false;
}

/// True if some frame has the pinch closed.
inline bool PinchClosed(const TrackRun& run) {
  for (const auto& line : run.lines)
    if (line.at("scene").at("pinch").at("closed").get<bool>()) return true;
  return false;
}

/// The frames on which the robot's pinch, closed once in a stroke, is open again while the
/// operator's thumb and index markers stay closed (within 2 mm of their closest in that
/// stroke; a stroke ends when they open further); none when the pinch holds as long as the
/// operator's does. Frames the mapping holds (initialization, going home) are skipped.
inline std::vector<int> PinchOpensWhileHeld(const TrackRun& run) {
  std::vector<int> opened;
  bool closed_once = false;
  double closest_m = 1e9;
  for (const auto& line : run.lines) {
    if (!line.at("status").at("hold_reason").is_null()) continue;
    const json* thumb = nullptr;
    const json* index = nullptr;
    for (const auto& tip : line.at("fingertips")) {
      if (!tip.value("detected", false)) continue;
      if (tip.at("finger") == "thumb") thumb = &tip;
      if (tip.at("finger") == "index") index = &tip;
    }
    if (!thumb || !index) continue;
    const auto a = thumb->at("position_m").get<std::vector<double>>();
    const auto b = index->at("position_m").get<std::vector<double>>();
    const double apart_m = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    if (apart_m > closest_m + 0.002) {
      closed_once = false;
      closest_m = apart_m;
      continue;
    }
    closest_m = std::min(closest_m, apart_m);
    if (line.at("scene").at("pinch").at("closed").get<bool>()) {
      closed_once = true;
    } else if (closed_once) {
      opened.push_back(line.at("frame").get<int>());
    }
  }
  return opened;
}

/// Every joint, mimic followers included (their positions worked out here from the URDF
/// rule), against its position limits, and its speed between consecutive frames against its
/// velocity limit; returns the number of violations (0 when safe).
inline int CountAllViolations(const TrackRun& run, const teleop::urdf::HandModel& model) {
  int violations = 0;
  std::vector<double> previous;
  double previous_s = 0.0;
  for (const auto& line : run.lines) {
    std::vector<double> q(model.joints().size(), 0.0);
    const auto& names = line.at("joint_state").at("name");
    for (size_t i = 0; i < names.size(); ++i)
      q[static_cast<size_t>(model.JointIndex(names[i]))] = line["joint_state"]["position"][i];
    for (size_t j = 0; j < q.size(); ++j) {
      const auto& joint = model.joints()[j];
      if (joint.mimic)
        q[j] = joint.mimic->multiplier * q[static_cast<size_t>(joint.mimic->source)] +
               joint.mimic->offset;
    }
    const double now_s = line.at("stamp_ns").get<double>() * 1e-9;
    for (size_t j = 0; j < q.size(); ++j) {
      const auto& joint = model.joints()[j];
      if (joint.type == teleop::urdf::JointType::kFixed) continue;
      if (q[j] < joint.lower - 1e-9 || q[j] > joint.upper + 1e-9) ++violations;
      if (!previous.empty() && now_s > previous_s && joint.velocity_limit > 0 &&
          std::abs(q[j] - previous[j]) / (now_s - previous_s) > joint.velocity_limit * (1 + 1e-6))
        ++violations;
    }
    previous = q;
    previous_s = now_s;
  }
  return violations;
}

}  // namespace teleop::test
