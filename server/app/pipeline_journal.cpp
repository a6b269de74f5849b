#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "server/app/pipeline.h"

namespace teleop::server::app {

using nlohmann::json;

void PipelineJournal::Reset(json config) {
  config_ = std::move(config);
  lines_.clear();
  exact_ = true;
}

void PipelineJournal::Add(const json& entry) {
  if (exact_) {
    if (lines_.size() < kMaxEntries) {
      lines_.push_back(entry.dump());
    } else {
      exact_ = false;  // too long a history to keep: a later recording replays approximately
      lines_.clear();
      lines_.shrink_to_fit();
    }
  }
  if (sink_) sink_(entry);
}

json PipelineJournal::Header() const {
  return {{"version", 1}, {"config", config_}, {"exact", exact_}, {"entries", lines_.size()}};
}

namespace {

[[noreturn]] void Bad(const json& entry, const std::string& why) {
  throw std::invalid_argument("journal entry " + entry.dump() + ": " + why);
}

std::vector<vision::FingertipObservation> Tips(const Pipeline& pipeline, const json& tips) {
  std::vector<vision::FingertipObservation> out;
  for (const auto& marker : FingerMarkers(pipeline.config())) {
    vision::FingertipObservation tip;
    tip.finger = marker.finger;
    tip.edges = marker.edges;
    if (tips.contains(marker.finger)) {
      tip.detected = true;
      tip.position_m = tips[marker.finger].get<std::array<double, 3>>();
    }
    out.push_back(std::move(tip));
  }
  return out;
}

}  // namespace

void ReplayJournalEntry(Pipeline& pipeline, const json& entry) {
  if (!entry.is_object() || !entry.contains("op") || !entry["op"].is_string())
    Bad(entry, "no \"op\"");
  const std::string op = entry["op"];
  try {
    if (op == "observe") {
      pipeline.ProcessObservations(entry.at("frame").get<int64_t>(),
                                   entry.at("stamp_ns").get<int64_t>(),
                                   Tips(pipeline, entry.at("tips")));
    } else if (op == "tick") {
      pipeline.TickAt(entry.at("mapper_ns").get<int64_t>());
    } else if (op == "init") {
      pipeline.StartInitialization();
    } else if (op == "estop") {
      pipeline.EStop();
    } else if (op == "resume") {
      pipeline.Resume();
    } else if (op == "clutch") {
      pipeline.SetClutch(entry.at("engaged").get<bool>());
    } else if (op == "play") {
      mapping::JointTrajectory trajectory;
      for (const auto& q : entry.at("positions").get<std::vector<std::vector<double>>>())
        trajectory.positions.push_back(
            Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
      trajectory.times_s = entry.at("times_s").get<std::vector<double>>();
      pipeline.PlayTrajectory(trajectory);
    } else if (op == "cancel_play") {
      pipeline.CancelTrajectory();
    } else if (op == "reanchor") {
      pipeline.Reanchor();
    } else if (op == "config") {
      pipeline.SetConfig(entry.at("patch"));
    } else if (op == "palm") {
      const auto values = entry.at("matrix").get<std::vector<double>>();
      if (values.size() != 16) Bad(entry, "palm matrix needs 16 numbers");
      Eigen::Isometry3d palm;
      palm.matrix() = Eigen::Map<const Eigen::Matrix4d>(values.data());
      pipeline.SetPalmFromCamera(palm);
    } else {
      Bad(entry, "unknown op '" + op + "'");
    }
  } catch (const json::exception& e) {
    Bad(entry, e.what());
  }
}

std::optional<RecordedJournal> ReadRecordedJournal(const std::string& dir) {
  const std::filesystem::path path = std::filesystem::path(dir) / "replay.jsonl";
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  RecordedJournal out;
  size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    ++line_number;
    if (end == std::string::npos) break;  // torn last line: the recording was cut off mid-write
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      throw std::runtime_error("malformed " + path.string() + " line " +
                               std::to_string(line_number));
    }
    if (line_number == 1) {
      out.header = std::move(j);
    } else if (j.contains("at")) {
      const int64_t at = j["at"].get<int64_t>();
      j.erase("at");
      out.live.emplace_back(at, std::move(j));
    } else {
      out.preroll.push_back(std::move(j));
    }
  }
  if (!out.header.is_object() || !out.header.contains("config")) {
    throw std::runtime_error(path.string() + ": no header line with the starting config");
  }
  return out;
}

}  // namespace teleop::server::app
