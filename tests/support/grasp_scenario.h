#pragma once

// What the grasp tests of the server share: the BH4 and its grasp configuration (one ball the
// hand can grasp), and the grasp scenario's true fingertips fed to the mapping without images.

#include <cstdint>
#include <string>
#include <vector>

#include "vision/fingertip.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_world.h"

namespace teleop::server::testing {

inline std::string Bh4Urdf() { return std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf"; }

/// The BH4's grasp configuration: a ball between thumb, index and middle.
inline std::string Bh4GraspConfig() {
  return std::string(TELEOP_TEST_DATA_DIR) + "/bh4_grasp_config.json";
}

/// The stamp of synthetic frame `frame` (kSyntheticFps).
inline int64_t SyntheticStampNs(int64_t frame) {
  return static_cast<int64_t>(static_cast<double>(frame) * 1e9 / vision::kSyntheticFps);
}

/// The grasp scenario's true fingertips at frame `frame`, as detected observations (camera
/// frame): still until frame 45, closed around the ball by 75, then held.
inline std::vector<vision::FingertipObservation> GraspScenarioTips(int64_t frame) {
  std::vector<vision::FingertipObservation> tips;
  for (const vision::MarkerPose& m : vision::SyntheticSceneAt("grasp", frame).markers) {
    vision::FingertipObservation o;
    o.finger = m.finger;
    o.edges = m.edges;
    o.detected = true;
    o.position_m = {m.center_m[0], m.center_m[1], m.center_m[2]};
    tips.push_back(o);
  }
  return tips;
}

}  // namespace teleop::server::testing
