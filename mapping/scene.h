#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/object.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// The virtual button (the paper's first task) in the robot palm frame: a round top face
/// (a fingertip within half_width_m of the push axis touches it) that moves down with
/// spring travel when a fingertip pushes into it.
struct ButtonOptions {
  /// Centre of the top face at rest, robot palm frame (m). Unset: placed automatically
  /// `offset_m` beyond the home tip of `finger` along `push_axis`.
  std::optional<Eigen::Vector3d> top_center_m;
  /// Unit direction a press moves the top face (into the button), palm frame. Unset: the
  /// direction `finger`'s tip moves at home when all its flexion variables increase.
  std::optional<Eigen::Vector3d> push_axis;
  std::string finger = "index";  ///< finger the automatic placement is made for
  double offset_m = 0.005;       ///< automatic placement: top face this far beyond the home tip
  double half_width_m = 0.015;   ///< radius of the top face around the push axis (m)
  double travel_m = 0.008;       ///< spring travel (m); the top face stops there
  double threshold_m = 0.005;    ///< pressed when pushed down at least this far (m)
};

/// The pinch (the paper's second task): two fingertips closer than a threshold.
struct PinchOptions {
  std::string finger_a = "thumb";
  std::string finger_b = "index";
  double threshold_m = 0.015;  ///< closed when the tips are closer than this (m)
};

/// An object to grasp (grasp::Object) and where it goes. Unset center_m: placed at the
/// centroid of the home fingertips of `between`, plus offset_m, so a scene works on any hand.
struct ObjectOptions {
  grasp::Object object;                     ///< shape, size, friction; its pose's rotation is kept
  std::optional<Eigen::Vector3d> center_m;  ///< object origin, robot palm frame (m)
  std::vector<std::string> between = {"thumb", "index", "middle"};
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  ///< automatic placement shift (m)
};

/// Options of the virtual scene.
struct SceneOptions {
  ButtonOptions button;
  PinchOptions pinch;
  std::vector<ObjectOptions> objects;  ///< none by default
  double contact_margin_m = 0.001;     ///< a link this close to an object touches it (m)
};

/// A fingertip target after the objects pushed it out to their surface.
struct SurfaceTarget {
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();  ///< robot palm frame (m)
  double squeeze_m = 0.0;  ///< how far the given target was inside an object (m)
  int object = -1;         ///< the object that moved it, -1 if none
};

/// Button state of one frame.
struct ButtonState {
  bool pressed = false;
  std::string by;             ///< finger pushing deepest, empty when nobody touches it
  double depression_m = 0.0;  ///< how far the top face is pushed down, 0..travel (m)
};

/// Pinch state of one frame.
struct PinchState {
  bool closed = false;
  double distance_m = 0.0;  ///< distance between the two tips (m); -1 if a finger is absent
};

/// The resolved button geometry (after automatic placement), robot palm frame.
struct ButtonGeometry {
  Eigen::Vector3d top_center_m = Eigen::Vector3d::Zero();  ///< top face centre at rest (m)
  Eigen::Vector3d push_axis = -Eigen::Vector3d::UnitZ();   ///< unit, into the button
  double half_width_m = 0.015;  ///< radius of the top face around the push axis (m)
  double travel_m = 0.008;      ///< spring travel (m)
  double threshold_m = 0.005;   ///< pressed at this depression (m)
  /// The finger the automatic placement was made for; empty when top_center_m was given.
  std::string placed_for;
};

/// Everything a viewer needs to draw the scene where Evaluate tests it: the resolved
/// button, the pinch rule, and the start pose the button was placed from.
struct SceneGeometry {
  ButtonGeometry button;
  std::vector<grasp::Object> objects;  ///< placed objects, robot palm frame
  double contact_margin_m = 0.001;     ///< contact margin (m)
  std::string pinch_finger_a, pinch_finger_b;
  double pinch_threshold_m = 0.015;           ///< closed below this tip distance (m)
  std::vector<std::string> home_joint_names;  ///< independent joints, URDF names
  Eigen::VectorXd home;  ///< the start pose the scene was placed from, same order (rad or m)
};

/// Scene state of one frame.
struct SceneState {
  ButtonState button;
  PinchState pinch;
  /// The geometry this state was evaluated against (shared, never null after Evaluate).
  std::shared_ptr<const SceneGeometry> geometry;
};

/// The virtual scene of the robot hand: evaluates the button and the pinch from the
/// commanded fingertip positions in the robot palm frame.
class Scene {
 public:
  /// Resolves the geometry against `model` at the start pose `home` (independent joints;
  /// empty: model.HomePositions()), placing the objects. Throws std::invalid_argument on an
  /// unknown finger name, a non-positive size, a bad object or a `home` of the wrong size.
  Scene(const urdf::HandModel& model, const SceneOptions& options,
        const Eigen::VectorXd& home = {});

  /// Scene state for tips indexed like model.fingers() (robot palm frame, m).
  SceneState Evaluate(const std::vector<Eigen::Vector3d>& tips_in_palm) const;
  /// Moves a fingertip target (palm frame, m) whose tip ball of radius `tip_radius_m` would
  /// enter an object out to touch its surface, along the surface normal: the step before IK.
  SurfaceTarget ConstrainToSurface(const Eigen::Vector3d& target_in_palm,
                                   double tip_radius_m) const;

  const ButtonGeometry& button() const { return geometry_->button; }
  /// The resolved geometry, shared with every SceneState Evaluate returns.
  const std::shared_ptr<const SceneGeometry>& geometry() const { return geometry_; }
  const SceneOptions& options() const { return options_; }

 private:
  SceneOptions options_;
  std::shared_ptr<const SceneGeometry> geometry_;
  std::vector<std::string> finger_names_;
  int pinch_a_ = -1, pinch_b_ = -1;
};

/// Unit direction the tip of `finger` moves at the pose `home` (empty: model.HomePositions())
/// when all its variables but the abduction increase together (the flexion direction for
/// hands whose positive angles curl).
Eigen::Vector3d FlexionDirection(const urdf::HandModel& model, int finger,
                                 const Eigen::VectorXd& home = {});

}  // namespace teleop::mapping
