#include "mapping/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::mapping {
namespace {

int RequireFinger(const urdf::HandModel& model, const std::string& name, const char* what) {
  const int index = model.FingerIndex(name);
  if (index < 0) throw std::invalid_argument(std::string(what) + ": unknown finger '" + name + "'");
  return index;
}

Eigen::VectorXd StartPose(const urdf::HandModel& model, const Eigen::VectorXd& home) {
  if (home.size() == 0) return model.HomePositions();
  if (home.size() != static_cast<Eigen::Index>(model.independent_joints().size()))
    throw std::invalid_argument("scene: the start pose has the wrong number of joints");
  return home;
}

}  // namespace

Eigen::Vector3d FlexionDirection(const urdf::HandModel& model, int finger,
                                 const Eigen::VectorXd& start) {
  const auto& variables = model.fingers().at(static_cast<size_t>(finger)).variables;
  const Eigen::VectorXd home = StartPose(model, start);
  const Eigen::Vector3d tip0 = model.TipInPalm(finger, model.FullPositions(home));
  Eigen::VectorXd moved = home;
  constexpr double kStep = 1e-3;
  // Every variable but the first (the abduction) when the finger has several.
  for (size_t v = variables.size() > 1 ? 1 : 0; v < variables.size(); ++v)
    moved[variables[v]] += kStep;
  const Eigen::Vector3d delta =
      model.TipInPalm(finger, model.FullPositions(model.Clamp(moved))) - tip0;
  if (delta.norm() < 1e-9) return -Eigen::Vector3d::UnitZ();
  return delta.normalized();
}

Scene::Scene(const urdf::HandModel& model, const SceneOptions& options,
             const Eigen::VectorXd& start)
    : options_(options) {
  const Eigen::VectorXd home = StartPose(model, start);
  const ButtonOptions& b = options_.button;
  if (!(b.half_width_m > 0) || !(b.travel_m > 0) || !(b.threshold_m > 0) ||
      b.threshold_m > b.travel_m)
    throw std::invalid_argument(
        "scene.button: half_width_m, travel_m, threshold_m must be > 0 and threshold_m <= "
        "travel_m");
  if (!(options_.pinch.threshold_m > 0))
    throw std::invalid_argument("scene.pinch.threshold_m must be > 0");
  for (const auto& f : model.fingers()) finger_names_.push_back(f.name);
  const int press_finger = RequireFinger(model, b.finger, "scene.button.finger");
  pinch_a_ = RequireFinger(model, options_.pinch.finger_a, "scene.pinch.fingers");
  pinch_b_ = RequireFinger(model, options_.pinch.finger_b, "scene.pinch.fingers");
  Eigen::Vector3d axis = b.push_axis ? *b.push_axis : FlexionDirection(model, press_finger, home);
  if (!(axis.norm() > 1e-9) || !axis.allFinite())
    throw std::invalid_argument("scene.button.push_axis must be a non-zero vector");
  axis.normalize();
  auto geometry = std::make_shared<SceneGeometry>();
  ButtonGeometry& button = geometry->button;
  button.push_axis = axis;
  if (b.top_center_m) {
    button.top_center_m = *b.top_center_m;
  } else {
    const Eigen::VectorXd full = model.FullPositions(home);
    button.top_center_m = model.TipInPalm(press_finger, full) + b.offset_m * axis;
    button.placed_for = b.finger;
  }
  button.half_width_m = b.half_width_m;
  button.travel_m = b.travel_m;
  button.threshold_m = b.threshold_m;
  geometry->pinch_finger_a = options_.pinch.finger_a;
  geometry->pinch_finger_b = options_.pinch.finger_b;
  geometry->pinch_threshold_m = options_.pinch.threshold_m;
  if (!(options_.contact_margin_m >= 0.0) || !std::isfinite(options_.contact_margin_m))
    throw std::invalid_argument("scene.contact_margin_m must be >= 0");
  geometry->contact_margin_m = options_.contact_margin_m;
  const Eigen::VectorXd home_full = model.FullPositions(home);
  for (const ObjectOptions& o : options_.objects) {
    grasp::Object object = o.object;
    if (o.center_m) {
      object.palm_from_object.translation() = *o.center_m;
    } else {
      if (o.between.empty()) throw std::invalid_argument("scene.objects: between names no finger");
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const std::string& f : o.between)
        sum += model.TipInPalm(RequireFinger(model, f, "scene.objects.between"), home_full);
      object.palm_from_object.translation() =
          sum / static_cast<double>(o.between.size()) + o.offset_m;
    }
    grasp::CheckObject(object);
    geometry->objects.push_back(std::move(object));
  }
  for (int j : model.independent_joints())
    geometry->home_joint_names.push_back(model.joints()[static_cast<size_t>(j)].name);
  geometry->home = home;
  geometry_ = std::move(geometry);
}

SurfaceTarget Scene::ConstrainToSurface(const Eigen::Vector3d& target, double tip_radius_m) const {
  SurfaceTarget out;
  out.target_m = target;
  const auto& objects = geometry_->objects;
  // Two passes: a target pushed out of one object into a neighbour is pushed once more.
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t o = 0; o < objects.size(); ++o) {
      const grasp::SurfacePoint s = grasp::ClosestSurfacePoint(objects[o], out.target_m);
      if (s.signed_distance_m >= tip_radius_m) continue;
      if (out.object < 0) out.squeeze_m = tip_radius_m - s.signed_distance_m;
      out.target_m = s.point_m + tip_radius_m * s.normal;
      out.object = static_cast<int>(o);
    }
  }
  return out;
}

SceneState Scene::Evaluate(const std::vector<Eigen::Vector3d>& tips) const {
  SceneState state;
  state.geometry = geometry_;
  const ButtonGeometry& button = geometry_->button;
  double deepest = 0.0;
  for (size_t i = 0; i < tips.size() && i < finger_names_.size(); ++i) {
    const Eigen::Vector3d rel = tips[i] - button.top_center_m;
    const double depth = rel.dot(button.push_axis);
    const double lateral = (rel - depth * button.push_axis).norm();
    // Touching: inside the footprint, pushed in, and not far below the travel (beside it).
    if (lateral > button.half_width_m || depth <= 0.0 || depth > button.travel_m + 0.03) continue;
    if (depth > deepest) {
      deepest = depth;
      state.button.by = finger_names_[i];
    }
  }
  state.button.depression_m = std::min(deepest, button.travel_m);
  state.button.pressed = state.button.depression_m >= button.threshold_m;
  if (!state.button.pressed && deepest <= 0.0) state.button.by.clear();
  const size_t a = static_cast<size_t>(pinch_a_), b = static_cast<size_t>(pinch_b_);
  if (a < tips.size() && b < tips.size()) {
    state.pinch.distance_m = (tips[a] - tips[b]).norm();
    state.pinch.closed = state.pinch.distance_m < options_.pinch.threshold_m;
  } else {
    state.pinch.distance_m = -1.0;
  }
  return state;
}

}  // namespace teleop::mapping
