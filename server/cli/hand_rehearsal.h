#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"
#include "vision/fingertip.h"

namespace teleop::server::cli {

/// What one synthetic scenario did to the hand when its ground-truth fingertips were fed
/// through the mapper (no rendering, no detection): what `track --source synthetic:NAME` gets.
struct Rehearsal {
  std::string scenario;
  int frames = 0;
  bool initialized = false;
  std::string refusal;                  ///< the last initialization refusal, empty if none
  int press_frames = 0;                 ///< frames with the button pressed
  std::vector<std::string> pressed_by;  ///< fingers that pressed it
  double min_pinch_m = -1.0;            ///< closest pinch distance (m); -1 if never measured
  bool pinch_closed = false;
  int limit_violations = 0;           ///< every joint, followers included, position and velocity
  int out_of_workspace = 0;           ///< finger-frames whose target was out of reach
  Eigen::VectorXd home;               ///< the start pose in force after initialization
  mapping::AutoHomeResult auto_home;  ///< robot.home "auto": the choice and its scores
};

/// Plays `scenario` of the synthetic operator (its ground-truth marker centres, in its own
/// palm frame vision::SyntheticPalmFromCamera(), with `markers` placed on the fingers) through
/// a TeleopMapper built with `options` (robot.home "auto" chooses its pose at initialization,
/// as in `track`), one frame per scenario frame at the scenario's rate. Throws
/// std::invalid_argument for an unknown scenario or bad options.
Rehearsal Rehearse(const urdf::HandModel& model, const mapping::MapperOptions& options,
                   const std::vector<vision::FingerMarker>& markers, const std::string& scenario);

}  // namespace teleop::server::cli
