#include "server/app/config.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "mapping/palm_frame.h"
#include "server/app/scene_objects_json.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument("config: " + where + " " + what);
}

void CheckKeys(const json& j, const std::string& where, const std::set<std::string>& allowed) {
  if (!j.is_object()) Fail(where.empty() ? "top level" : where, "must be an object");
  for (const auto& [key, value] : j.items()) {
    if (!allowed.count(key)) {
      throw std::invalid_argument("config: unknown key '" +
                                  (where.empty() ? key : where + "." + key) + "'");
    }
  }
}

double Number(const json& j, const std::string& where) {
  if (!j.is_number()) Fail(where, "must be a number");
  return j.get<double>();
}

double Positive(const json& j, const std::string& where) {
  const double v = Number(j, where);
  if (!(v > 0)) Fail(where, "must be > 0");
  return v;
}

int Integer(const json& j, const std::string& where) {
  if (!j.is_number_integer()) Fail(where, "must be an integer");
  return j.get<int>();
}

bool Boolean(const json& j, const std::string& where) {
  if (!j.is_boolean()) Fail(where, "must be true or false");
  return j.get<bool>();
}

std::string String(const json& j, const std::string& where) {
  if (!j.is_string() || j.get<std::string>().empty()) Fail(where, "must be a non-empty string");
  return j.get<std::string>();
}

Eigen::Vector3d Vector3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) Fail(where, "must be an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = Number(j[i], where + "[" + std::to_string(i) + "]");
  return v;
}

json VectorJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

Eigen::Matrix3d MatrixRows(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) Fail(where, "must be 3 rows of 3 numbers");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    m.row(r) = Vector3(j[r], where + "[" + std::to_string(r) + "]").transpose();
  try {
    mapping::CheckRotation(m, "x");
  } catch (const std::invalid_argument&) {
    Fail(where, "must be a rotation matrix (orthonormal, det +1)");
  }
  return m;
}

json MatrixJson(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}

void ApplyFinger(FingerConfig& f, const json& j, const std::string& where) {
  CheckKeys(j, where,
            {"tip_link", "tip_offset_m", "marker_edges", "human_length_m", "k", "follow"});
  if (j.contains("tip_link")) f.tip_link = String(j["tip_link"], where + ".tip_link");
  if (j.contains("tip_offset_m"))
    f.tip_offset_m = Vector3(j["tip_offset_m"], where + ".tip_offset_m");
  if (j.contains("follow"))
    f.follow = j["follow"].is_null() ? "" : String(j["follow"], where + ".follow");
  if (j.contains("marker_edges") && j["marker_edges"].is_null()) {
    f.marker_edges = 0;
  } else if (j.contains("marker_edges")) {
    f.marker_edges = Integer(j["marker_edges"], where + ".marker_edges");
    if (f.marker_edges < 3 || f.marker_edges > 8) Fail(where + ".marker_edges", "must be 3..8");
  }
  if (j.contains("human_length_m"))
    f.human_length_m = Positive(j["human_length_m"], where + ".human_length_m");
  if (j.contains("k")) {
    if (j["k"].is_null()) {
      f.k.reset();
    } else {
      if (!j["k"].is_number()) Fail(where + ".k", "must be a number or null");
      f.k = j["k"].get<double>();
      if (!(*f.k > 0)) Fail(where + ".k", "must be > 0 (or null)");
    }
  }
}

void ApplyFingers(TeleopConfig& c, const json& j) {
  if (!j.is_object()) Fail("fingers", "must be an object keyed by finger name");
  for (const auto& [name, value] : j.items()) {
    const std::string where = "fingers." + name;
    if (value.is_null()) {  // a hand without this finger
      const std::string removed = name;
      std::erase_if(c.fingers, [&](const FingerConfig& f) { return f.name == removed; });
      continue;
    }
    FingerConfig* f = nullptr;
    for (auto& existing : c.fingers)
      if (existing.name == name) f = &existing;
    if (!f) {
      if (!value.is_object() || !value.contains("tip_link"))
        Fail(where,
             "is a new finger: it needs tip_link (and marker_edges, or follow, or neither "
             "to hold)");
      c.fingers.push_back({name, "", 0, mapping::DefaultHumanLength(name), std::nullopt, ""});
      f = &c.fingers.back();
    }
    ApplyFinger(*f, value, where);
  }
  std::set<int> edges;
  for (const auto& f : c.fingers)
    if (f.marker_edges > 0 && f.follow.empty() && !edges.insert(f.marker_edges).second)
      Fail("fingers." + f.name + ".marker_edges", "is used by two fingers");
}

void ApplyPalm(TeleopConfig& c, const json& j) {
  CheckKeys(j, "palm", {"palm_from_camera", "camera_from_palm", "R_RH"});
  if (j.contains("palm_from_camera") && j.contains("camera_from_palm"))
    Fail("palm", "takes palm_from_camera or camera_from_palm, not both");
  if (j.contains("palm_from_camera")) {
    c.palm_from_camera =
        j["palm_from_camera"].is_null()
            ? std::nullopt
            : std::optional(TransformFromJson(j["palm_from_camera"], "palm.palm_from_camera"));
  }
  if (j.contains("camera_from_palm")) {
    if (j["camera_from_palm"].is_null()) {
      c.palm_from_camera.reset();
    } else {
      c.palm_from_camera =
          TransformFromJson(j["camera_from_palm"], "palm.camera_from_palm").inverse();
    }
  }
  if (j.contains("R_RH")) c.robot_from_human = RotationFromJson(j["R_RH"], "palm.R_RH");
}

void ApplyInit(mapping::InitOptions& o, const json& j) {
  CheckKeys(j, "init", {"frames", "max_spread_m"});
  if (j.contains("frames")) {
    o.frames = Integer(j["frames"], "init.frames");
    if (o.frames < 1) Fail("init.frames", "must be at least 1");
  }
  if (j.contains("max_spread_m")) o.max_spread_m = Positive(j["max_spread_m"], "init.max_spread_m");
}

void ApplyFilter(mapping::FilterOptions& o, const json& j) {
  CheckKeys(j, "filter", {"enabled", "min_cutoff_hz", "beta", "d_cutoff_hz"});
  if (j.contains("enabled")) o.enabled = Boolean(j["enabled"], "filter.enabled");
  if (j.contains("min_cutoff_hz"))
    o.min_cutoff_hz = Positive(j["min_cutoff_hz"], "filter.min_cutoff_hz");
  if (j.contains("beta")) {
    o.beta = Number(j["beta"], "filter.beta");
    if (o.beta < 0) Fail("filter.beta", "must be >= 0");
  }
  if (j.contains("d_cutoff_hz")) o.d_cutoff_hz = Positive(j["d_cutoff_hz"], "filter.d_cutoff_hz");
}

void ApplyPalmMotion(mapping::PalmMotionOptions& o, const json& j) {
  CheckKeys(j, "palm_motion", {"threshold_m", "settle_speed_mps", "settle_s", "auto_clutch"});
  if (j.contains("threshold_m"))
    o.threshold_m = Positive(j["threshold_m"], "palm_motion.threshold_m");
  if (j.contains("settle_speed_mps"))
    o.settle_speed_mps = Positive(j["settle_speed_mps"], "palm_motion.settle_speed_mps");
  if (j.contains("settle_s"))
    o.settle_ns =
        static_cast<int64_t>(std::llround(1e9 * Positive(j["settle_s"], "palm_motion.settle_s")));
  if (j.contains("auto_clutch"))
    o.auto_clutch = Boolean(j["auto_clutch"], "palm_motion.auto_clutch");
}

void ApplySafety(mapping::SafetyOptions& o, const json& j) {
  CheckKeys(j, "safety",
            {"lost_timeout_s", "stale_timeout_s", "max_dt_s", "velocity_scale", "default_velocity",
             "workspace_tolerance_m"});
  if (j.contains("workspace_tolerance_m")) {
    o.workspace_tolerance_m = Number(j["workspace_tolerance_m"], "safety.workspace_tolerance_m");
    if (o.workspace_tolerance_m < 0) Fail("safety.workspace_tolerance_m", "must be >= 0");
  }
  if (j.contains("lost_timeout_s"))
    o.lost_timeout_s = Positive(j["lost_timeout_s"], "safety.lost_timeout_s");
  if (j.contains("stale_timeout_s"))
    o.stale_timeout_s = Positive(j["stale_timeout_s"], "safety.stale_timeout_s");
  if (j.contains("max_dt_s")) o.max_dt_s = Positive(j["max_dt_s"], "safety.max_dt_s");
  if (j.contains("velocity_scale")) {
    o.velocity_scale = Positive(j["velocity_scale"], "safety.velocity_scale");
    if (o.velocity_scale > 1.0) Fail("safety.velocity_scale", "must be in (0, 1]");
  }
  if (j.contains("default_velocity"))
    o.default_velocity = Positive(j["default_velocity"], "safety.default_velocity");
}

void ApplyButton(mapping::ButtonOptions& b, bool& mapped, const json& j) {
  const std::string w = "scene.button";
  CheckKeys(j, w,
            {"top_center_m", "push_axis", "finger", "offset_m", "half_width_m", "travel_m",
             "threshold_m"});
  if (j.contains("top_center_m"))
    b.top_center_m = j["top_center_m"].is_null()
                         ? std::nullopt
                         : std::optional(Vector3(j["top_center_m"], w + ".top_center_m"));
  if (j.contains("push_axis")) {
    mapped = j["push_axis"].is_string();
    if (mapped && j["push_axis"].get<std::string>() != "mapped")
      Fail(w + ".push_axis", "must be [x, y, z], \"mapped\" or null");
    if (j["push_axis"].is_null() || mapped) {
      b.push_axis.reset();
    } else {
      Eigen::Vector3d axis = Vector3(j["push_axis"], w + ".push_axis");
      if (axis.norm() < 1e-9) Fail(w + ".push_axis", "must not be zero");
      // Normalizing a unit vector again can change its last bits: a saved axis loads as is.
      if (std::abs(axis.norm() - 1.0) > 1e-12) axis.normalize();
      b.push_axis = axis;
    }
  }
  if (j.contains("finger")) b.finger = String(j["finger"], w + ".finger");
  if (j.contains("offset_m")) b.offset_m = Number(j["offset_m"], w + ".offset_m");
  if (j.contains("half_width_m")) b.half_width_m = Positive(j["half_width_m"], w + ".half_width_m");
  if (j.contains("travel_m")) b.travel_m = Positive(j["travel_m"], w + ".travel_m");
  if (j.contains("threshold_m")) b.threshold_m = Positive(j["threshold_m"], w + ".threshold_m");
  if (b.threshold_m > b.travel_m) Fail(w + ".threshold_m", "must not exceed travel_m");
}

void ApplyScene(TeleopConfig& c, const json& j) {
  mapping::SceneOptions& o = c.scene;
  CheckKeys(j, "scene", {"button", "pinch", "objects", "contact_margin_m"});
  if (j.contains("button")) ApplyButton(o.button, c.push_axis_mapped, j["button"]);
  if (j.contains("objects")) o.objects = ParseSceneObjects(j["objects"], "scene.objects");
  if (j.contains("contact_margin_m")) {
    o.contact_margin_m = Number(j["contact_margin_m"], "scene.contact_margin_m");
    if (!(o.contact_margin_m >= 0)) Fail("scene.contact_margin_m", "must be >= 0");
  }
  if (j.contains("pinch")) {
    const json& p = j["pinch"];
    CheckKeys(p, "scene.pinch", {"fingers", "threshold_m", "assist"});
    if (p.contains("assist")) {
      if (!p["assist"].is_boolean()) Fail("scene.pinch.assist", "must be true or false");
      c.pinch_assist = p["assist"].get<bool>();
    }
    if (p.contains("fingers")) {
      if (!p["fingers"].is_array() || p["fingers"].size() != 2)
        Fail("scene.pinch.fingers", "must be an array of 2 finger names");
      o.pinch.finger_a = String(p["fingers"][0], "scene.pinch.fingers[0]");
      o.pinch.finger_b = String(p["fingers"][1], "scene.pinch.fingers[1]");
    }
    if (p.contains("threshold_m"))
      o.pinch.threshold_m = Positive(p["threshold_m"], "scene.pinch.threshold_m");
  }
}

void ApplyRobot(TeleopConfig& c, const json& j) {
  CheckKeys(j, "robot", {"home", "locked_joints", "auto_home"});  // auto_home: GET's report
  if (j.contains("locked_joints")) {
    const json& locked = j["locked_joints"];
    if (!locked.is_array()) Fail("robot.locked_joints", "must be an array of joint names");
    c.locked_joints.clear();
    for (size_t i = 0; i < locked.size(); ++i)
      c.locked_joints.push_back(
          String(locked[i], "robot.locked_joints[" + std::to_string(i) + "]"));
  }
  if (!j.contains("home")) return;
  const json& home = j["home"];
  if (home.is_string() && home.get<std::string>() == "auto") {
    c.robot_home_auto = true;
    c.robot_home.clear();
    return;
  }
  if (!home.is_object())
    Fail("robot.home", "must be \"auto\" or an object: joint name -> position (rad)");
  c.robot_home_auto = false;
  for (const auto& [joint, value] : home.items()) {
    if (value.is_null()) {
      c.robot_home.erase(joint);
    } else {
      const double q = Number(value, "robot.home." + joint);
      if (!std::isfinite(q)) Fail("robot.home." + joint, "must be finite");
      c.robot_home[joint] = q;
    }
  }
}

/// The robot.home positions over the model's home; throws naming the key.
Eigen::VectorXd RobotHome(const TeleopConfig& config, const urdf::HandModel& model) {
  Eigen::VectorXd home = model.HomePositions();
  for (const auto& [name, q] : config.robot_home) {
    const std::string where = "robot.home." + name;
    const int index = model.JointIndex(name);
    if (index < 0) Fail(where, "names no joint of the hand model '" + model.name() + "'");
    const urdf::Joint& joint = model.joints()[index];
    if (joint.independent_index < 0) Fail(where, "is not an independent joint (fixed or mimic)");
    if (!(q >= joint.lower && q <= joint.upper)) {
      std::ostringstream what;
      what << "= " << q << " is outside the joint limits [" << joint.lower << ", " << joint.upper
           << "]";
      Fail(where, what.str());
    }
    home[joint.independent_index] = q;
  }
  const std::string problem = model.LimitProblem(home);
  if (!problem.empty()) Fail("robot.home", "would put " + problem);
  return home;
}

}  // namespace

Eigen::Isometry3d TransformFromJson(const nlohmann::json& j, const std::string& where) {
  CheckKeys(j, where, {"translation_m", "rotation", "rpy"});
  if (j.contains("rotation") && j.contains("rpy")) Fail(where, "takes rotation or rpy, not both");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (j.contains("translation_m"))
    t.translation() = Vector3(j["translation_m"], where + ".translation_m");
  if (j.contains("rotation")) t.linear() = MatrixRows(j["rotation"], where + ".rotation");
  if (j.contains("rpy")) {
    const Eigen::Vector3d rpy = Vector3(j["rpy"], where + ".rpy");
    t.linear() = mapping::RotationFromRpy(rpy[0], rpy[1], rpy[2]);
  }
  return t;
}

nlohmann::json TransformToJson(const Eigen::Isometry3d& t) {
  return {{"translation_m", VectorJson(t.translation())}, {"rotation", MatrixJson(t.linear())}};
}

Eigen::Matrix3d RotationFromJson(const nlohmann::json& j, const std::string& where) {
  if (j.is_array()) return MatrixRows(j, where);
  if (!j.is_object()) Fail(where, "must be a 3x3 array, {\"rpy\":[r,p,y]} or {\"matrix\":[[...]]}");
  CheckKeys(j, where, {"rpy", "matrix"});
  if (j.contains("rpy") == j.contains("matrix")) Fail(where, "takes exactly one of rpy or matrix");
  if (j.contains("matrix")) return MatrixRows(j["matrix"], where + ".matrix");
  const Eigen::Vector3d rpy = Vector3(j["rpy"], where + ".rpy");
  return mapping::RotationFromRpy(rpy[0], rpy[1], rpy[2]);
}

TeleopConfig DefaultConfig() {
  TeleopConfig c;
  for (const auto& m : vision::DefaultFingerMarkers()) {
    c.fingers.push_back({m.finger, m.finger + "_tip", m.edges,
                         mapping::DefaultHumanLength(m.finger), std::nullopt, ""});
  }
  return c;
}

TeleopConfig ApplyConfigJson(const TeleopConfig& base, const nlohmann::json& patch) {
  TeleopConfig c = base;
  CheckKeys(patch, "",
            {"fingers", "palm", "init", "filter", "safety", "scene", "robot", "robot_output",
             "palm_motion"});
  if (patch.contains("fingers")) ApplyFingers(c, patch["fingers"]);
  if (patch.contains("palm")) ApplyPalm(c, patch["palm"]);
  if (patch.contains("init")) ApplyInit(c.init, patch["init"]);
  if (patch.contains("filter")) ApplyFilter(c.filter, patch["filter"]);
  if (patch.contains("safety")) ApplySafety(c.safety, patch["safety"]);
  if (patch.contains("palm_motion")) ApplyPalmMotion(c.palm_motion, patch["palm_motion"]);
  if (patch.contains("scene")) ApplyScene(c, patch["scene"]);
  if (patch.contains("robot")) ApplyRobot(c, patch["robot"]);
  if (patch.contains("robot_output"))
    c.robot_output = ApplyRobotOutputJson(c.robot_output, patch["robot_output"]);
  return c;
}

TeleopConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read config file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (
      const json::exception& e) {  // parse_error, or out_of_range for a number overflow (1e999)
    throw std::runtime_error("config file '" + path + "' is not valid JSON: " + e.what());
  }
  try {
    return ApplyConfigJson(DefaultConfig(), j);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

nlohmann::json ConfigToJson(const TeleopConfig& c) {
  json fingers = json::object();
  for (const auto& f : c.fingers) {
    fingers[f.name] = {{"tip_link", f.tip_link},
                       {"tip_offset_m", VectorJson(f.tip_offset_m)},
                       {"marker_edges", f.marker_edges > 0 ? json(f.marker_edges) : json(nullptr)},
                       {"follow", f.follow.empty() ? json(nullptr) : json(f.follow)},
                       {"human_length_m", f.human_length_m},
                       {"k", f.k ? json(*f.k) : json(nullptr)}};
  }
  json palm = {{"palm_from_camera",
                c.palm_from_camera ? TransformToJson(*c.palm_from_camera) : json(nullptr)},
               {"R_RH", MatrixJson(c.robot_from_human)}};
  const auto& b = c.scene.button;
  // The push axis and the pinch assist in force: robot.home "auto" turns both on, so a copy
  // of robot.auto_home into robot.home (config.save included) keeps what "auto" did.
  const bool mapped = c.push_axis_mapped || c.robot_home_auto;
  json button = {{"top_center_m", b.top_center_m ? VectorJson(*b.top_center_m) : json(nullptr)},
                 {"push_axis", b.push_axis ? VectorJson(*b.push_axis)
                               : mapped    ? json("mapped")
                                           : json(nullptr)},
                 {"finger", b.finger},
                 {"offset_m", b.offset_m},
                 {"half_width_m", b.half_width_m},
                 {"travel_m", b.travel_m},
                 {"threshold_m", b.threshold_m}};
  return {{"fingers", fingers},
          {"palm", palm},
          {"init", {{"frames", c.init.frames}, {"max_spread_m", c.init.max_spread_m}}},
          {"filter",
           {{"enabled", c.filter.enabled},
            {"min_cutoff_hz", c.filter.min_cutoff_hz},
            {"beta", c.filter.beta},
            {"d_cutoff_hz", c.filter.d_cutoff_hz}}},
          {"palm_motion",
           {{"threshold_m", c.palm_motion.threshold_m},
            {"settle_speed_mps", c.palm_motion.settle_speed_mps},
            {"settle_s", 1e-9 * static_cast<double>(c.palm_motion.settle_ns)},
            {"auto_clutch", c.palm_motion.auto_clutch}}},
          {"safety",
           {{"lost_timeout_s", c.safety.lost_timeout_s},
            {"stale_timeout_s", c.safety.stale_timeout_s},
            {"max_dt_s", c.safety.max_dt_s},
            {"velocity_scale", c.safety.velocity_scale},
            {"default_velocity", c.safety.default_velocity},
            {"workspace_tolerance_m", c.safety.workspace_tolerance_m}}},
          {"scene",
           {{"button", button},
            {"pinch",
             {{"fingers", {c.scene.pinch.finger_a, c.scene.pinch.finger_b}},
              {"threshold_m", c.scene.pinch.threshold_m},
              {"assist", c.pinch_assist || c.robot_home_auto}}},
            {"objects", SceneObjectsJson(c.scene.objects)},
            {"contact_margin_m", c.scene.contact_margin_m}}},
          {"robot",
           {{"home", c.robot_home_auto      ? json("auto")
                     : c.robot_home.empty() ? json::object()
                                            : json(c.robot_home)},
            {"locked_joints", c.locked_joints}}},
          {"robot_output", RobotOutputConfigJson(c.robot_output)}};
}

std::vector<urdf::FingerSpec> FingerSpecs(const TeleopConfig& config) {
  std::vector<urdf::FingerSpec> specs;
  for (const auto& f : config.fingers) specs.push_back({f.name, f.tip_link, f.tip_offset_m});
  return specs;
}

std::vector<vision::FingerMarker> FingerMarkers(const TeleopConfig& config) {
  std::vector<vision::FingerMarker> markers;
  for (const auto& f : config.fingers) {
    if (f.marker_edges > 0 && f.follow.empty()) markers.push_back({f.name, f.marker_edges});
  }
  return markers;
}

mapping::MapperOptions MapperOptionsFor(const TeleopConfig& config, const urdf::HandModel& model) {
  mapping::MapperOptions o;
  for (const auto& finger : model.fingers()) {
    mapping::FingerMappingOptions m{mapping::DefaultHumanLength(finger.name), std::nullopt, -1,
                                    true};
    for (const auto& f : config.fingers) {
      if (f.name != finger.name) continue;
      m = {f.human_length_m, f.k, -1, f.marker_edges > 0 && f.follow.empty()};
      if (f.follow.empty()) continue;
      m.follow = model.FingerIndex(f.follow);
      if (m.follow < 0)
        Fail("fingers." + f.name + ".follow", "names no finger: '" + f.follow + "'");
    }
    o.fingers.push_back(m);
  }
  o.robot_from_human = config.robot_from_human;
  o.init = config.init;
  o.filter = config.filter;
  o.safety = config.safety;
  o.scene = config.scene;
  o.home = RobotHome(config, model);
  o.auto_home = config.robot_home_auto;
  o.pinch_assist = config.pinch_assist;
  o.mapped_push_axis = config.push_axis_mapped;
  for (size_t i = 0; i < config.locked_joints.size(); ++i) {
    const std::string where = "robot.locked_joints[" + std::to_string(i) + "]";
    const int index = model.JointIndex(config.locked_joints[i]);
    if (index < 0)
      Fail(where, "'" + config.locked_joints[i] + "' names no joint of the hand model '" +
                      model.name() + "'");
    const int variable = model.joints()[index].independent_index;
    if (variable < 0) Fail(where, "'" + config.locked_joints[i] + "' is not an independent joint");
    o.ik.locked_variables.push_back(variable);
  }
  return o;
}

}  // namespace teleop::server::app
