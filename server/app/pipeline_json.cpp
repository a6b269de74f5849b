#include <cmath>
#include <cstdint>
#include <string>

#include "server/app/pipeline.h"
#include "server/app/scene_objects_json.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

json Stamp(int64_t stamp_ns) {
  int64_t sec = stamp_ns / 1000000000, nanosec = stamp_ns % 1000000000;
  if (nanosec < 0) {
    nanosec += 1000000000;
    --sec;
  }
  return {{"sec", sec}, {"nanosec", nanosec}};
}

json Vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

json Fingertip(const vision::FingertipObservation& f) {
  json j = {{"finger", f.finger}, {"edges", f.edges}, {"detected", f.detected}};
  if (f.detected) {
    j["position_m"] = f.position_m;
    j["left_px"] = f.left_px;
    j["right_px"] = f.right_px;
    j["epipolar_px"] = f.epipolar_px;
  }
  return j;
}

json MarkerListJson(const vision::MarkerList& list,
                    const std::vector<vision::FingerMarker>& table) {
  json a = json::array();
  for (const auto& m : list) {
    json finger = nullptr;
    for (const auto& row : table)
      if (row.edges == m.edges) finger = row.finger;
    json outline = json::array();
    for (const auto& p : m.outline) outline.push_back({p.x, p.y});
    a.push_back({{"finger", finger},
                 {"edges", m.edges},
                 {"centroid", {m.centroid_px.x, m.centroid_px.y}},
                 {"outline", outline}});
  }
  return a;
}

}  // namespace

json SceneGeometryJson(const mapping::SceneGeometry& g) {
  const mapping::ButtonGeometry& b = g.button;
  json objects = json::array();
  for (const grasp::Object& o : g.objects) objects.push_back(PlacedObjectJson(o));
  return {{"objects", objects},
          {"contact_margin_m", g.contact_margin_m},
          {"button",
           {{"top_center_m", {b.top_center_m.x(), b.top_center_m.y(), b.top_center_m.z()}},
            {"push_axis", {b.push_axis.x(), b.push_axis.y(), b.push_axis.z()}},
            {"half_width_m", b.half_width_m},
            {"travel_m", b.travel_m},
            {"threshold_m", b.threshold_m},
            {"placed_for", b.placed_for.empty() ? json(nullptr) : json(b.placed_for)}}},
          {"pinch",
           {{"fingers", json::array({g.pinch_finger_a, g.pinch_finger_b})},
            {"threshold_m", g.pinch_threshold_m}}},
          {"home", {{"name", g.home_joint_names}, {"position", Vec(g.home)}}}};
}

json SceneMsg(const mapping::SceneState& scene, bool include_geometry) {
  json j = {{"button",
             {{"pressed", scene.button.pressed},
              {"by", scene.button.pressed ? json(scene.button.by) : json(nullptr)},
              {"depression_m", scene.button.depression_m}}},
            {"pinch", {{"closed", scene.pinch.closed}, {"distance_m", scene.pinch.distance_m}}}};
  if (include_geometry)
    j["geometry"] = scene.geometry ? SceneGeometryJson(*scene.geometry) : json(nullptr);
  return j;
}

json FrameSceneMsg(const FrameResult& r, bool include_geometry) {
  json j = SceneMsg(r.mapping.scene, include_geometry);
  if (!r.grasp.active) return j;
  std::vector<std::string> names;
  std::vector<double> squeeze;
  for (const auto& f : r.mapping.fingers) {
    names.push_back(f.name);
    squeeze.push_back(f.squeeze_m);
  }
  j.update(GraspStateJson(r.grasp, names, squeeze));
  return j;
}

json StatusMsg(const FrameResult& r) {
  const mapping::HandStatus& h = r.mapping.hand;
  json fingers = json::array();
  for (const auto& f : r.mapping.fingers) {
    fingers.push_back({{"finger", f.name},
                       {"state", mapping::FingerStateName(f.state)},
                       {"detected", f.detected},
                       {"out_of_workspace", f.out_of_workspace},
                       {"clamp_distance_m", f.clamp_distance_m},
                       {"k", f.k}});
    if (h.initialized) {
      fingers.back()["target_in_palm_m"] = {f.target_in_palm.x(), f.target_in_palm.y(),
                                            f.target_in_palm.z()};
      fingers.back()["tip_in_palm_m"] = {f.tip_in_palm.x(), f.tip_in_palm.y(), f.tip_in_palm.z()};
    }
  }
  return {{"calibrated", r.calibrated},
          {"initialized", h.initialized},
          {"initializing", h.initializing},
          {"init_progress", h.init_progress},
          {"init_refusal", h.init_refusal.empty() ? json(nullptr) : json(h.init_refusal)},
          {"estop", h.estop},
          {"clutch", h.clutch},
          {"stale", h.stale},
          {"playing", h.playing},
          {"hold_reason", h.hold_reason.empty() ? json(nullptr) : json(h.hold_reason)},
          {"limit_violations", r.mapping.limit_violations},
          {"palm_motion",
           {{"moved", r.palm_motion.moved},
            {"shift_m", r.palm_motion.shift_m},
            {"settled", r.palm_motion.settled},
            {"auto_clutch", r.palm_motion.clutch}}},
          {"fingers", fingers}};
}

json TrackLine(const FrameResult& r) {
  json tips = json::array();
  for (const auto& f : r.fingertips) tips.push_back(Fingertip(f));
  json line = {{"frame", r.frame},
               {"stamp_ns", r.stamp_ns},
               {"fingertips", tips},
               {"joint_state", {{"name", r.joint_names}, {"position", Vec(r.mapping.positions)}}},
               {"status", StatusMsg(r)},
               {"scene", FrameSceneMsg(r, false)}};
  if (r.skew_ns != 0) {  // cameras that exposed apart: each one's stamp (images:DIR reads them)
    line["left_stamp_ns"] = r.skew_ns > 0 ? r.stamp_ns - r.skew_ns : r.stamp_ns;
    line["right_stamp_ns"] = r.skew_ns < 0 ? r.stamp_ns + r.skew_ns : r.stamp_ns;
  }
  return line;
}

json JointStatesMsg(const FrameResult& r, bool include_mimic, int64_t epoch_offset_ns) {
  json j = {{"header", {{"stamp", Stamp(r.stamp_ns + epoch_offset_ns)}, {"frame_id", r.root_link}}},
            {"name", r.joint_names},
            {"position", Vec(r.mapping.positions)},
            {"velocity", Vec(r.mapping.velocities)},
            {"effort", json::array()}};
  if (include_mimic) {
    for (size_t i = 0; i < r.mimic_joint_names.size(); ++i) {
      const auto at = static_cast<Eigen::Index>(i);
      j["name"].push_back(r.mimic_joint_names[i]);
      j["position"].push_back(r.mimic_positions[at]);
      j["velocity"].push_back(at < r.mimic_velocities.size() ? r.mimic_velocities[at] : 0.0);
    }
  }
  return j;
}

json TfMsg(const FrameResult& r, int64_t epoch_offset_ns) {
  const json header = {{"stamp", Stamp(r.stamp_ns + epoch_offset_ns)}, {"frame_id", r.root_link}};
  json transforms = json::array();
  for (size_t i = 0; i < r.link_names.size() && i < r.link_poses.size(); ++i) {
    if (r.link_names[i] == r.root_link) continue;
    const Eigen::Vector3d t = r.link_poses[i].translation();
    const Eigen::Quaterniond q(r.link_poses[i].rotation());
    transforms.push_back(
        {{"header", header},
         {"child_frame_id", r.link_names[i]},
         {"transform",
          {{"translation", {{"x", t.x()}, {"y", t.y()}, {"z", t.z()}}},
           {"rotation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}}}});
  }
  return {{"transforms", transforms}};
}

json FingertipMarkersMsg(const FrameResult& r, int64_t epoch_offset_ns) {
  const json header = {{"stamp", Stamp(r.stamp_ns + epoch_offset_ns)}, {"frame_id", r.root_link}};
  const auto sphere = [&header](int id, const std::string& ns, const Eigen::Vector3d& p,
                                json color) {
    return json{{"header", header},
                {"ns", ns},
                {"id", id},
                {"type", 2},  // SPHERE
                {"action", 0},
                {"pose",
                 {{"position", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}},
                  {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}}},
                {"scale", {{"x", 0.008}, {"y", 0.008}, {"z", 0.008}}},
                {"color", std::move(color)},
                {"lifetime", {{"sec", 0}, {"nanosec", 0}}},
                {"frame_locked", false},
                {"points", json::array()},
                {"colors", json::array()},
                {"text", ""},
                {"mesh_resource", ""},
                {"mesh_use_embedded_materials", false}};
  };
  json markers = json::array();
  if (!r.mapping.hand.initialized) {
    json clear =
        sphere(0, "fingertips", Eigen::Vector3d::Zero(), {{"r", 0}, {"g", 0}, {"b", 0}, {"a", 0}});
    clear["action"] = 3;  // DELETEALL
    markers.push_back(std::move(clear));
    return {{"markers", markers}};
  }
  int i = 0;
  for (const auto& f : r.mapping.fingers) {
    markers.push_back(
        sphere(2 * i, f.name, f.tip_in_palm, {{"r", 0.1}, {"g", 0.8}, {"b", 0.2}, {"a", 1.0}}));
    markers.push_back(sphere(2 * i + 1, f.name + "_target", f.target_in_palm,
                             {{"r", 1.0}, {"g", 0.55}, {"b", 0.0}, {"a", 0.8}}));
    ++i;
  }
  return {{"markers", markers}};
}

json RosTime(int64_t stamp_ns) { return Stamp(stamp_ns); }

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8) |
                       static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (two ? static_cast<uint8_t>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

json CompressedImageMsg(const std::string& jpeg, int64_t stamp_ns, const std::string& frame_id) {
  return {{"header", {{"stamp", Stamp(stamp_ns)}, {"frame_id", frame_id}}},
          {"format", "jpeg"},
          {"data", Base64(jpeg)}};
}

json MarkersMsg(const FrameResult& r, const std::vector<vision::FingerMarker>& table) {
  json matched = json::array();
  for (const auto& f : r.fingertips) {
    if (!f.detected) continue;
    matched.push_back(
        {{"finger", f.finger}, {"position_m", f.position_m}, {"epipolar_px", f.epipolar_px}});
  }
  const auto refused = [](const std::vector<vision::RefusedMarker>& list) {
    json a = json::array();
    for (const auto& one : list) {
      a.push_back({{"centre_px", {one.centre_px.x, one.centre_px.y}},
                   {"reason", vision::MarkerRefusalName(one.reason)}});
    }
    return a;
  };
  return {{"left", MarkerListJson(r.left_markers, table)},
          {"right", MarkerListJson(r.right_markers, table)},
          {"matched", matched},
          {"refused", {{"left", refused(r.left_refused)}, {"right", refused(r.right_refused)}}}};
}

json TimingsJson(const StageTimings& t) {
  return {{"detect_us", t.detect_us},
          {"match_us", t.match_us},
          {"map_us", t.map_us},
          {"ik_us", t.ik_us},
          {"total_us", t.total_us}};
}

JointCommand CommandFrom(const FrameResult& r) {
  JointCommand c;
  c.stamp_ns = r.stamp_ns;
  c.name = r.joint_names;
  c.position.assign(r.mapping.positions.data(),
                    r.mapping.positions.data() + r.mapping.positions.size());
  c.velocity.assign(r.mapping.velocities.data(),
                    r.mapping.velocities.data() + r.mapping.velocities.size());
  return c;
}

}  // namespace teleop::server::app
