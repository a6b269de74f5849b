#include "server/app/scene_objects_json.h"

#include <Eigen/Geometry>
#include <memory>
#include <set>
#include <stdexcept>

#include "mapping/palm_frame.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument("config: " + where + " " + what);
}

double PositiveAt(const json& j, const std::string& where) {
  if (!j.is_number() || !(j.get<double>() > 0)) Fail(where, "must be a number > 0");
  return j.get<double>();
}

Eigen::Vector3d Vector3At(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) Fail(where, "must be an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) Fail(where, "must be an array of 3 numbers");
    v[i] = j[i].get<double>();
  }
  return v;
}

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

mapping::ObjectOptions ParseOne(const json& j, const std::string& w) {
  static const std::set<std::string> kKeys = {"name",   "shape",    "radius_m",   "length_m",
                                              "size_m", "mesh",     "mesh_scale", "friction",
                                              "rpy",    "center_m", "between",    "offset_m"};
  if (!j.is_object()) Fail(w, "must be an object");
  for (const auto& [key, value] : j.items()) {
    if (!kKeys.count(key)) Fail(w, "has an unknown key \"" + key + "\"");
  }
  if (!j.contains("shape") || !j["shape"].is_string()) Fail(w + ".shape", "must be a shape name");
  mapping::ObjectOptions o;
  grasp::Object& g = o.object;
  try {
    g.shape = grasp::ParseShape(j["shape"].get<std::string>());
  } catch (const std::invalid_argument& e) {
    Fail(w + ".shape", e.what());
  }
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty())
      Fail(w + ".name", "must be a non-empty string");
    g.name = j["name"];
  }
  if (j.contains("radius_m")) g.radius_m = PositiveAt(j["radius_m"], w + ".radius_m");
  if (j.contains("length_m")) g.length_m = PositiveAt(j["length_m"], w + ".length_m");
  if (j.contains("size_m")) {
    g.box_size_m = Vector3At(j["size_m"], w + ".size_m");
    if (!(g.box_size_m.minCoeff() > 0)) Fail(w + ".size_m", "must be 3 numbers > 0");
  }
  if (j.contains("mesh_scale")) g.mesh_scale = PositiveAt(j["mesh_scale"], w + ".mesh_scale");
  if (j.contains("mesh")) {
    if (!j["mesh"].is_string()) Fail(w + ".mesh", "must be the path of an OBJ file");
    g.mesh_path = j["mesh"];
  }
  if (g.shape == grasp::ShapeType::kMesh) {
    if (g.mesh_path.empty()) Fail(w + ".mesh", "is needed for a mesh object");
    try {
      g.mesh = std::make_shared<grasp::TriangleMesh>(grasp::LoadObjMesh(g.mesh_path, g.mesh_scale));
    } catch (const std::runtime_error& e) {
      Fail(w + ".mesh", e.what());
    }
  }
  if (j.contains("friction")) {
    if (!j["friction"].is_number() || !(j["friction"].get<double>() >= 0))
      Fail(w + ".friction", "must be a number >= 0");
    g.friction = j["friction"];
  }
  if (j.contains("rpy")) {
    const Eigen::Vector3d rpy = Vector3At(j["rpy"], w + ".rpy");
    g.palm_from_object.linear() = mapping::RotationFromRpy(rpy[0], rpy[1], rpy[2]);
  }
  if (j.contains("center_m") && !j["center_m"].is_null())
    o.center_m = Vector3At(j["center_m"], w + ".center_m");
  if (j.contains("between")) {
    if (!j["between"].is_array() || j["between"].empty())
      Fail(w + ".between", "must be an array of finger names");
    o.between.clear();
    for (const json& f : j["between"]) {
      if (!f.is_string()) Fail(w + ".between", "must be an array of finger names");
      o.between.push_back(f);
    }
  }
  if (j.contains("offset_m")) o.offset_m = Vector3At(j["offset_m"], w + ".offset_m");
  return o;
}

}  // namespace

std::vector<mapping::ObjectOptions> ParseSceneObjects(const json& j, const std::string& where) {
  if (!j.is_array()) Fail(where, "must be an array of objects");
  std::vector<mapping::ObjectOptions> out;
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(ParseOne(j[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

json SceneObjectsJson(const std::vector<mapping::ObjectOptions>& objects) {
  json out = json::array();
  for (const mapping::ObjectOptions& o : objects) {
    const grasp::Object& g = o.object;
    json j = {{"name", g.name},
              {"shape", grasp::ShapeName(g.shape)},
              {"radius_m", g.radius_m},
              {"length_m", g.length_m},
              {"size_m", Vec(g.box_size_m)},
              {"friction", g.friction},
              {"rpy", Vec(mapping::RpyFromRotation(g.palm_from_object.linear()))},
              {"center_m", o.center_m ? Vec(*o.center_m) : json(nullptr)},
              {"between", o.between},
              {"offset_m", Vec(o.offset_m)}};
    if (!g.mesh_path.empty()) {
      j["mesh"] = g.mesh_path;
      j["mesh_scale"] = g.mesh_scale;
    }
    out.push_back(std::move(j));
  }
  return out;
}

json PlacedObjectJson(const grasp::Object& g) {
  const Eigen::Quaterniond q(g.palm_from_object.linear());
  json j = {{"name", g.name},
            {"shape", grasp::ShapeName(g.shape)},
            {"radius_m", g.radius_m},
            {"length_m", g.length_m},
            {"size_m", Vec(g.box_size_m)},
            {"friction", g.friction},
            {"pose",
             {{"position_m", Vec(g.palm_from_object.translation())},
              {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}}}};
  if (!g.mesh_path.empty()) {
    j["mesh"] = g.mesh_path;
    j["mesh_scale"] = g.mesh_scale;
  }
  return j;
}

}  // namespace teleop::server::app
