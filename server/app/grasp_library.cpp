#include "server/app/grasp_library.h"

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "server/app/scene_objects_json.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

[[noreturn]] void Bad(const std::string& what) { throw std::invalid_argument("grasp: " + what); }

double NumberAt(const json& j, const char* key, double fallback) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number()) Bad(std::string("object.") + key + " must be a number");
  return j[key].get<double>();
}

Eigen::Vector3d Vector3At(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) Bad(where + " must be an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) Bad(where + " must be an array of 3 numbers");
    v[i] = j[i].get<double>();
  }
  return v;
}

std::string IsoStamp(int64_t stamp_ns) {
  const std::time_t seconds = static_cast<std::time_t>(stamp_ns / 1000000000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  char millis[8];
  std::snprintf(millis, sizeof millis, ".%03dZ", static_cast<int>(stamp_ns / 1000000 % 1000));
  return std::string(text) + millis;
}

/// The id stem of a name: lower-case ASCII letters and digits, one '-' between words.
std::string Slug(const std::string& name) {
  std::string slug;
  for (const char c : name) {
    const char lower = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
    if ((lower >= 'a' && lower <= 'z') || (lower >= '0' && lower <= '9')) {
      slug += lower;
    } else if (!slug.empty() && slug.back() != '-') {
      slug += '-';
    }
  }
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  if (slug.size() > 60) slug.resize(60);
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  return slug.empty() ? "grasp" : slug;
}

}  // namespace

std::filesystem::path DefaultGraspsDir() {
  if (const char* dir = std::getenv("XDG_DATA_HOME"); dir != nullptr && *dir == '/')
    return std::filesystem::path(dir) / "bh4-teleop" / "grasps";
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
    return std::filesystem::path(home) / ".local" / "share" / "bh4-teleop" / "grasps";
  return "bh4-teleop-grasps";
}

std::string UrdfHash(const std::string& text) {
  uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

json MakeGraspRecord(const GraspSnapshot& s) {
  if (!s.model) Bad("no hand model");
  if (!s.geometry || s.geometry->objects.empty())
    Bad("the scene has no object to grasp (add one under scene.objects)");
  const urdf::HandModel& model = *s.model;
  int object = 0;
  for (size_t o = 0; o < s.state.contacts_per_object.size(); ++o)
    if (s.state.contacts_per_object[o] > s.state.contacts_per_object[static_cast<size_t>(object)])
      object = static_cast<int>(o);
  const Eigen::VectorXd full = model.FullPositions(s.positions);
  json names = json::array(), positions = json::array();
  for (size_t i = 0; i < model.independent_joints().size(); ++i) {
    names.push_back(model.joints()[static_cast<size_t>(model.independent_joints()[i])].name);
    positions.push_back(s.positions[static_cast<Eigen::Index>(i)]);
  }
  json mimic_names = json::array(), mimic_positions = json::array();
  for (size_t j = 0; j < model.joints().size(); ++j) {
    const urdf::Joint& joint = model.joints()[j];
    if (!joint.mimic || joint.type == urdf::JointType::kFixed) continue;
    mimic_names.push_back(joint.name);
    mimic_positions.push_back(full[static_cast<Eigen::Index>(j)]);
  }
  json tips = json::object();
  for (size_t f = 0; f < model.fingers().size(); ++f)
    tips[model.fingers()[f].name] = Vec(model.TipInPalm(static_cast<int>(f), full));
  json contacts = json::array();
  for (size_t i = 0; i < s.state.contacts.size(); ++i) {
    const grasp::HandContact& c = s.state.contacts[i];
    if (c.object != object) continue;
    contacts.push_back({{"link", s.state.contact_links[i]},
                        {"point_m", Vec(c.point_m)},
                        {"normal", Vec(c.normal)},
                        {"depth_m", c.depth_m}});
  }
  const grasp::Object& o = s.geometry->objects[static_cast<size_t>(object)];
  grasp::GraspQuality q;
  if (static_cast<size_t>(object) < s.state.quality.size())
    q = s.state.quality[static_cast<size_t>(object)];
  json object_json = PlacedObjectJson(o);
  object_json["index"] = object;
  return {{"format", kGraspFormat},
          {"version", kGraspFormatVersion},
          {"name", s.name},
          {"stamp", IsoStamp(s.stamp_ns)},
          {"stamp_ns", s.stamp_ns},
          {"hand", {{"name", model.name()}, {"urdf_fnv1a64", UrdfHash(s.urdf_text)}}},
          {"joint_state", {{"name", names}, {"position", positions}}},
          {"mimic_joint_state", {{"name", mimic_names}, {"position", mimic_positions}}},
          {"fingertips_m", tips},
          {"k", s.k},
          {"object", object_json},
          {"contact_margin_m", s.geometry->contact_margin_m},
          {"contacts", contacts},
          {"quality",
           {{"force_closure", q.force_closure},
            {"epsilon", q.epsilon},
            {"volume", q.volume},
            {"contacts", contacts.size()}}}};
}

grasp::Object ObjectFromJson(const json& j) {
  if (!j.is_object()) Bad("'object' must be an object");
  if (!j.contains("shape") || !j["shape"].is_string()) Bad("object.shape must be a shape name");
  grasp::Object o;
  o.shape = grasp::ParseShape(j["shape"].get<std::string>());
  if (j.contains("name") && j["name"].is_string()) o.name = j["name"];
  o.radius_m = NumberAt(j, "radius_m", o.radius_m);
  o.length_m = NumberAt(j, "length_m", o.length_m);
  o.friction = NumberAt(j, "friction", o.friction);
  o.mesh_scale = NumberAt(j, "mesh_scale", o.mesh_scale);
  if (j.contains("size_m")) o.box_size_m = Vector3At(j["size_m"], "object.size_m");
  if (!j.contains("pose") || !j["pose"].is_object()) Bad("object.pose must be an object");
  const json& pose = j["pose"];
  o.palm_from_object.translation() =
      Vector3At(pose.value("position_m", json()), "object.pose.position_m");
  const json q = pose.value("quaternion_xyzw", json());
  if (!q.is_array() || q.size() != 4 || !q[0].is_number() || !q[1].is_number() ||
      !q[2].is_number() || !q[3].is_number())
    Bad("object.pose.quaternion_xyzw must be an array of 4 numbers");
  const Eigen::Quaterniond rotation(q[3].get<double>(), q[0].get<double>(), q[1].get<double>(),
                                    q[2].get<double>());
  if (!(rotation.norm() > 0.5)) Bad("object.pose.quaternion_xyzw must be a unit quaternion");
  o.palm_from_object.linear() = rotation.normalized().toRotationMatrix();
  if (o.shape == grasp::ShapeType::kMesh) {
    if (!j.contains("mesh") || !j["mesh"].is_string()) Bad("object.mesh must be an OBJ path");
    o.mesh_path = j["mesh"];
    try {
      o.mesh = std::make_shared<grasp::TriangleMesh>(grasp::LoadObjMesh(o.mesh_path, o.mesh_scale));
    } catch (const std::runtime_error& e) {
      Bad(std::string("object.mesh: ") + e.what());
    }
  }
  grasp::CheckObject(o);
  return o;
}

Eigen::VectorXd RecordPositions(const json& record, const urdf::HandModel& model) {
  const json state = record.value("joint_state", json());
  if (!state.is_object() || !state.value("name", json()).is_array() ||
      !state.value("position", json()).is_array() ||
      state["name"].size() != state["position"].size())
    Bad("'joint_state' must have 'name' and 'position' arrays of one length");
  Eigen::VectorXd positions(static_cast<Eigen::Index>(model.independent_joints().size()));
  for (size_t i = 0; i < model.independent_joints().size(); ++i) {
    const std::string& name =
        model.joints()[static_cast<size_t>(model.independent_joints()[i])].name;
    const auto at = std::find(state["name"].begin(), state["name"].end(), name);
    if (at == state["name"].end()) Bad("the grasp has no position for the hand's joint " + name);
    const json& value = state["position"][static_cast<size_t>(at - state["name"].begin())];
    if (!value.is_number()) Bad("the position of joint " + name + " must be a number");
    positions[static_cast<Eigen::Index>(i)] = value.get<double>();
  }
  return positions;
}

GraspEvaluation EvaluateGraspRecord(const json& record, const urdf::HandModel& model,
                                    const std::shared_ptr<const grasp::HandCollision>& collision,
                                    const grasp::Object* object) {
  if (!collision) Bad("the hand has no collision geometry");
  GraspEvaluation out;
  out.positions = RecordPositions(record, model);
  const grasp::Object target = object ? *object : ObjectFromJson(record.value("object", json()));
  const json margin = record.value("contact_margin_m", json(0.001));
  if (!margin.is_number() || margin.get<double>() < 0)
    Bad("'contact_margin_m' must be a number >= 0");
  const grasp::ContactFinder finder(collision, {target}, margin.get<double>());
  const std::vector<grasp::HandContact> contacts =
      finder.Find(model.LinkPosesInRoot(model.FullPositions(out.positions)));
  out.contacts = static_cast<int>(contacts.size());
  out.quality = ObjectQuality(target, contacts, 0);
  return out;
}

void CheckGraspName(const std::string& name) {
  if (name.empty() || name.size() > 80) Bad("'name' must be 1 to 80 bytes");
  if (name.find_first_not_of(' ') == std::string::npos) Bad("'name' must not be only spaces");
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      Bad("'name' must not contain control characters");
}

bool IsGraspId(const std::string& id) {
  if (id.empty() || id.size() > 80 || id.front() == '-') return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
  });
}

json LoadGraspRecord(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read grasp file " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  json record = json::parse(text.str(), nullptr, false);
  if (record.is_discarded() || !record.is_object())
    throw std::runtime_error("grasp file " + path.string() + " is not a JSON object");
  if (record.value("format", "") != kGraspFormat)
    throw std::runtime_error("grasp file " + path.string() + " is not a " + kGraspFormat +
                             " record");
  if (record.value("version", 0) != kGraspFormatVersion)
    throw std::runtime_error("grasp file " + path.string() + " has an unknown version");
  return record;
}

std::filesystem::path GraspLibrary::PathOf(const std::string& id) const {
  if (!IsGraspId(id))
    throw std::invalid_argument("'" + id + "' is not a grasp id (letters a-z, digits, '-')");
  return dir_ / (id + ".json");
}

json GraspLibrary::Save(json record) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("cannot create the grasps folder " + dir_.string());
  std::string stem = Slug(record.value("name", ""));
  if (stem == "cancel") stem = "grasp-cancel";  // POST grasps/cancel is a route of its own
  std::string id = stem;
  for (int n = 2; std::filesystem::exists(PathOf(id)); ++n) id = stem + "-" + std::to_string(n);
  record["id"] = id;
  common::WriteFileAtomically(PathOf(id).string(), record.dump(2) + "\n");
  return record;
}

std::vector<json> GraspLibrary::List() const {
  std::vector<json> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string id = entry.path().stem().string();
    if (entry.path().extension() != ".json" || !IsGraspId(id)) continue;
    json record;
    try {
      record = LoadGraspRecord(entry.path());
    } catch (const std::runtime_error&) {
      continue;  // not a grasp (or half-written by hand): not listed
    }
    const json object = record.value("object", json::object());
    out.push_back(
        {{"id", id},
         {"name", record.value("name", "")},
         {"stamp", record.value("stamp", "")},
         {"stamp_ns", record.value("stamp_ns", int64_t{0})},
         {"hand", record.value("hand", json::object())},
         {"object", {{"name", object.value("name", "")}, {"shape", object.value("shape", "")}}},
         {"quality", record.value("quality", json::object())}});
  }
  std::sort(out.begin(), out.end(), [](const json& a, const json& b) {
    if (a["stamp_ns"] != b["stamp_ns"]) return a["stamp_ns"] > b["stamp_ns"];
    return a["id"] < b["id"];
  });
  return out;
}

std::optional<json> GraspLibrary::Get(const std::string& id) const {
  const std::filesystem::path path = PathOf(id);
  if (!std::filesystem::exists(path)) return std::nullopt;
  json record = LoadGraspRecord(path);
  record["id"] = id;
  return record;
}

bool GraspLibrary::Remove(const std::string& id) {
  std::error_code ec;
  return std::filesystem::remove(PathOf(id), ec);
}

}  // namespace teleop::server::app
