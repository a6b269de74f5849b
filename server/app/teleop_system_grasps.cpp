#include <chrono>
#include <fstream>
#include <sstream>

#include "mapping/safety.h"
#include "server/app/grasp_trajectory.h"
#include "server/app/teleop_system.h"

namespace teleop::server::app {
namespace {

/// args["id"] if it is a grasp id, else a 400 in `error`.
std::optional<std::string> IdArg(const nlohmann::json& args, ServiceResult* error) {
  if (!args.is_object() || !args.contains("id") || !args["id"].is_string()) {
    *error = ServiceResult::Error(400, "bad_request", "needs {\"id\": GRASP_ID}");
    return std::nullopt;
  }
  const std::string id = args["id"];
  if (!IsGraspId(id)) {
    *error = ServiceResult::Error(
        400, "bad_id",
        "'" + id.substr(0, 80) + "' is not a grasp id (1 to 80 of a-z, 0-9 and '-')");
    return std::nullopt;
  }
  return id;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

ServiceResult TeleopSystem::SaveGrasp(const nlohmann::json& args) {
  if (!args.is_object() || !args.contains("name") || !args["name"].is_string())
    return ServiceResult::Error(400, "bad_request", "grasps.save needs {\"name\": TEXT}");
  try {
    CheckGraspName(args["name"]);
  } catch (const std::invalid_argument& e) {
    return ServiceResult::Error(400, "bad_name", e.what());
  }
  const mapping::MapperOutput& last = pipeline_->mapper().last();
  // The scene in force (a config.put since the last frame already counts).
  const auto geometry = pipeline_->mapper().scene().geometry();
  if (!geometry || geometry->objects.empty())
    return ServiceResult::Error(409, "no_object",
                                "the scene has no object to grasp (add one under scene.objects)");
  if (!pipeline_->collision())
    return ServiceResult::Error(409, "no_collision", "the hand has no collision geometry");
  GraspSnapshot snapshot;
  snapshot.name = args["name"];
  snapshot.model = &pipeline_->model();
  snapshot.urdf_text = ReadText(options_.urdf_path);
  snapshot.positions =
      last.positions.size() > 0 ? last.positions : pipeline_->model().HomePositions();
  snapshot.geometry = geometry;
  snapshot.state = GraspMonitor(pipeline_->collision(), pipeline_->model())
                       .Evaluate(geometry, snapshot.positions);
  snapshot.k = nlohmann::json::object();
  const nlohmann::json mapping = pipeline_->GetMapping();
  for (const auto& [finger, values] : mapping["fingers"].items()) snapshot.k[finger] = values["k"];
  snapshot.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  try {
    return ServiceResult::Ok(grasps_.Save(MakeGraspRecord(snapshot)));
  } catch (const std::exception& e) {
    return ServiceResult::Error(500, "save_failed", e.what());
  }
}

ServiceResult TeleopSystem::ListGrasps() const {
  nlohmann::json list = nlohmann::json::array();
  for (nlohmann::json& summary : grasps_.List()) list.push_back(std::move(summary));
  return ServiceResult::Ok({{"dir", grasps_.dir().string()}, {"grasps", list}});
}

ServiceResult TeleopSystem::GetGrasp(const nlohmann::json& args) const {
  ServiceResult error;
  const auto id = IdArg(args, &error);
  if (!id) return error;
  std::optional<nlohmann::json> record;
  try {
    record = grasps_.Get(*id);
  } catch (const std::runtime_error& e) {
    return ServiceResult::Error(500, "bad_grasp_file", e.what());
  }
  if (!record) return ServiceResult::Error(404, "not_found", "no grasp '" + *id + "'");
  return ServiceResult::Ok(std::move(*record));
}

ServiceResult TeleopSystem::DeleteGrasp(const nlohmann::json& args) {
  ServiceResult error;
  const auto id = IdArg(args, &error);
  if (!id) return error;
  if (!grasps_.Remove(*id)) return ServiceResult::Error(404, "not_found", "no grasp '" + *id + "'");
  return ServiceResult::Ok({{"deleted", *id}});
}

ServiceResult TeleopSystem::PlanGrasp(const nlohmann::json& args, bool execute) {
  const ServiceResult found = GetGrasp(args);
  if (found.status != 200) return found;
  const nlohmann::json* record = &found.body;
  const std::string id = args["id"];  // GetGrasp checked it
  const mapping::TeleopMapper& mapper = pipeline_->mapper();
  std::optional<GraspTrajectory> planned;
  try {
    planned = MakeGraspTrajectory(
        *record, pipeline_->model(), mapper.options().ik,
        mapping::JointLimiter(pipeline_->model(), mapper.options().safety).velocity_limits(),
        mapper.last().positions);
  } catch (const std::invalid_argument& e) {
    return ServiceResult::Error(400, "bad_grasp", e.what());
  }
  const std::string root =
      pipeline_->model().links()[static_cast<size_t>(pipeline_->model().root_link())].name;
  nlohmann::json trajectory = JointTrajectoryJson(*planned, root);
  if (!execute) return ServiceResult::Ok(std::move(trajectory));
  const mapping::HandStatus& hand = mapper.last().hand;
  if (hand.estop) return ServiceResult::Error(409, "estop", "the e-stop is engaged: resume first");
  if (!hand.initialized)
    return ServiceResult::Error(409, "not_initialized", "initialize the mapping first");
  const std::string saved_hash =
      record->value("hand", nlohmann::json::object()).value("urdf_fnv1a64", "");
  if (saved_hash != UrdfHash(ReadText(options_.urdf_path)))
    return ServiceResult::Error(
        409, "other_hand", "grasp '" + id + "' was saved with another URDF than the one driven");
  try {
    pipeline_->PlayTrajectory(planned->trajectory);
  } catch (const std::invalid_argument& e) {
    return ServiceResult::Error(409, "cannot_play", e.what());
  }
  return ServiceResult::Ok({{"playing", true},
                            {"id", id},
                            {"duration_s", planned->trajectory.times_s.back()},
                            {"trajectory", std::move(trajectory)}});
}

ServiceResult TeleopSystem::CancelGrasp() {
  const bool was_playing = pipeline_->mapper().playing();
  pipeline_->CancelTrajectory();
  return ServiceResult::Ok({{"playing", false}, {"cancelled", was_playing}});
}

}  // namespace teleop::server::app
