#include "server/app/grasp_trajectory.h"

#include <cmath>
#include <cstdint>
#include <set>
#include <stdexcept>

#include "server/app/grasp_library.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

/// The links from finger `finger`'s tip up to the root.
std::set<std::string> FingerLinks(const urdf::HandModel& model, int finger) {
  std::set<std::string> links;
  int link = model.fingers()[static_cast<size_t>(finger)].tip_link;
  while (link >= 0 && link != model.root_link()) {
    links.insert(model.links()[static_cast<size_t>(link)].name);
    const int joint = model.links()[static_cast<size_t>(link)].parent_joint;
    if (joint < 0) break;
    link = model.joints()[static_cast<size_t>(joint)].parent_link;
  }
  return links;
}

json Duration(double seconds) {
  const auto whole = static_cast<int64_t>(std::floor(seconds));
  return {{"sec", whole}, {"nanosec", static_cast<int64_t>(std::llround((seconds - whole) * 1e9))}};
}

}  // namespace

GraspTrajectory MakeGraspTrajectory(const json& record, const urdf::HandModel& model,
                                    const mapping::IkOptions& ik,
                                    const Eigen::VectorXd& velocity_limits,
                                    const Eigen::VectorXd& start) {
  const Eigen::VectorXd grasp = RecordPositions(record, model);
  if (start.size() != grasp.size())
    throw std::invalid_argument("trajectory: the start pose has the wrong size");
  const json contacts = record.value("contacts", json::array());
  if (!contacts.is_array()) throw std::invalid_argument("grasp: 'contacts' must be an array");
  const Eigen::VectorXd full = model.FullPositions(grasp);
  std::vector<Eigen::Vector3d> targets;
  for (size_t f = 0; f < model.fingers().size(); ++f) {
    const std::set<std::string> links = FingerLinks(model, static_cast<int>(f));
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (const json& c : contacts) {
      if (!c.is_object() || !c.value("link", json()).is_string()) continue;
      const json n = c.value("normal", json());
      if (!links.count(c["link"].get<std::string>()) || !n.is_array() || n.size() != 3 ||
          !n[0].is_number() || !n[1].is_number() || !n[2].is_number())
        continue;
      normal += Eigen::Vector3d(n[0].get<double>(), n[1].get<double>(), n[2].get<double>());
    }
    const Eigen::Vector3d tip = model.TipInPalm(static_cast<int>(f), full);
    targets.push_back(
        normal.norm() > 1e-9 ? Eigen::Vector3d(tip + kPreGraspOpenM * normal.normalized()) : tip);
  }
  Eigen::VectorXd pre = grasp;
  mapping::HandIk(model, ik).SolveHand(targets, pre);
  const Eigen::VectorXd planned = velocity_limits * kTrajectorySpeedFraction;
  GraspTrajectory out;
  for (int j : model.independent_joints())
    out.joint_names.push_back(model.joints()[static_cast<size_t>(j)].name);
  const double t0 = mapping::SegmentDuration(start, pre, planned, 0.2);
  const double t1 = t0 + mapping::SegmentDuration(pre, grasp, planned, 0.2);
  out.trajectory.positions = {pre, grasp};
  out.trajectory.times_s = {t0, t1};
  return out;
}

json JointTrajectoryJson(const GraspTrajectory& t, const std::string& frame_id) {
  json points = json::array();
  for (size_t i = 0; i < t.trajectory.positions.size(); ++i) {
    const Eigen::VectorXd& q = t.trajectory.positions[i];
    points.push_back({{"positions", std::vector<double>(q.data(), q.data() + q.size())},
                      {"velocities", std::vector<double>(static_cast<size_t>(q.size()), 0.0)},
                      {"accelerations", json::array()},
                      {"effort", json::array()},
                      {"time_from_start", Duration(t.trajectory.times_s[i])}});
  }
  return {{"header", {{"stamp", {{"sec", 0}, {"nanosec", 0}}}, {"frame_id", frame_id}}},
          {"joint_names", t.joint_names},
          {"points", points}};
}

}  // namespace teleop::server::app
