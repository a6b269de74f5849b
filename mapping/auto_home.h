#pragma once

#include <Eigen/Core>
#include <vector>

#include "mapping/ik_types.h"
#include "mapping/scene.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// The operator motions the automatic start pose is chosen for (human palm frame H, m) and
/// the search budget. Checked by ChooseAutoHome (std::invalid_argument when not positive).
struct AutoHomeOptions {
  /// Distance of the thumb and index markers when the pinch is closed: the markers sit on
  /// the nails, so the tips stop about two finger half-thicknesses short of their midpoint.
  double pinch_gap_m = 0.02;
  /// A button press: the button finger's tip moves this far palmward (-z of H).
  double press_m = 0.025;
  /// Free motion every observed finger must be able to follow along +-x, +-y, +-z of H.
  double reach_m = 0.01;
  /// Time the operator takes to close a pinch or make a press (s): the robot, at its
  /// velocity limits, must get there in it (the synthetic operator's pinch closes in about
  /// 0.5 s and stays closed 0.3 s; its press takes 0.6 s to full depth).
  double motion_s = 0.8;
  /// Candidate poses the search scores (each re-solves the motions of the fingers whose
  /// joints the candidate changes); bounds its time.
  int max_evaluations = 1000;
};

/// What the automatic start pose is chosen from: the operator's start pose and the mapping.
struct AutoHomeInput {
  std::vector<Eigen::Vector3d> start_tips_h;  ///< r_iH(0) per model finger, human palm frame (m)
  std::vector<bool> observed;  ///< per finger: it follows a marker (else it holds, no motion)
  std::vector<double> k;       ///< k_i per finger
  Eigen::Matrix3d robot_from_human = Eigen::Matrix3d::Identity();  ///< R_RH
  SceneOptions scene;    ///< the pinch fingers and the button (finger, axis, offset)
  IkOptions ik;          ///< the solver's options; locked_variables stay at `base`
  Eigen::VectorXd base;  ///< start of the search and value of locked joints (independent)
  /// Velocity limit per independent joint (rad/s or m/s, followers included, as the joint
  /// limiter applies them); empty: no limit (motions take no time).
  Eigen::VectorXd velocity_limits;
};

/// The chosen start pose and how well the modelled motions work from it.
struct AutoHomeResult {
  Eigen::VectorXd home;           ///< independent joints, within every limit (followers too)
  double pinch_distance_m = 0.0;  ///< distance of the mapped thumb and index targets, closed pinch
  /// Distance of the two tips at the closed pinch with the pinch assist (its meeting point)
  double assisted_pinch_m = 0.0;
  double press_depth_m = 0.0;  ///< how far the modelled press pushes the button down (m)
  double reach_error_m = 0.0;  ///< summed IK misses of the modelled motions' targets (m)
  int evaluations = 0;         ///< cost evaluations used
};

/// Chooses robot.home "auto": the start pose r_iR(0) from which the mapped motions
/// r_iR(0) + k_i R_RH (r_iH(t) - r_iH(0)) of the operator, starting at `input.start_tips_h`,
/// work. The closing pinch (human tips moving toward their midpoint until pinch_gap_m apart)
/// must close with the pinch assist robot.home "auto" runs (PinchAssist: the gap its meeting
/// point, sought from the mapped targets' midpoint, leaves), the mapped press must push the button
/// (placed from the pose, as Scene does) past its threshold (both within motion_s at the
/// velocity limits: a motion the limits need longer for counts as done only in part), and every
/// observed finger's mapped free motion must stay reachable. Each candidate is scored by solving
/// those targets from it with the IK (so clamping, mimic-aware limits and shared joints count as
/// they will when running); a deterministic pattern search over the free joints within their bounds
/// keeps the best. Throws std::invalid_argument for wrong sizes or bad options.
AutoHomeResult ChooseAutoHome(const urdf::HandModel& model, const AutoHomeInput& input,
                              const AutoHomeOptions& options = {});

}  // namespace teleop::mapping
