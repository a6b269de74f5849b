#include "server/cli/hand_rehearsal.h"

#include <algorithm>
#include <cmath>

#include "vision/synthetic_world.h"

namespace teleop::server::cli {

Rehearsal Rehearse(const urdf::HandModel& model, const mapping::MapperOptions& options,
                   const std::vector<vision::FingerMarker>& markers, const std::string& scenario) {
  const int64_t frames = vision::SyntheticScenarioFrames(scenario);
  const double fps = vision::SyntheticScenarioFps(scenario);
  const Eigen::Isometry3d palm_from_camera = vision::SyntheticPalmFromCamera();
  mapping::TeleopMapper mapper(model, options);
  mapper.StartInitialization();
  Rehearsal out;
  out.scenario = scenario;
  for (int64_t i = 0; i < frames; ++i) {
    const vision::SyntheticScene scene =
        vision::SyntheticSceneAt(scenario, i, {1280, 720}, markers);
    mapping::HandObservation obs;
    obs.stamp_ns = static_cast<int64_t>(std::llround(static_cast<double>(i) * 1e9 / fps));
    obs.tips.resize(model.fingers().size());
    for (const vision::MarkerPose& marker : scene.markers) {
      const int finger = model.FingerIndex(marker.finger);
      if (finger < 0) continue;
      const Eigen::Vector3d in_camera(marker.center_m[0], marker.center_m[1], marker.center_m[2]);
      obs.tips[static_cast<size_t>(finger)] = {true, palm_from_camera * in_camera};
    }
    const mapping::MapperOutput r = mapper.Update(obs);
    ++out.frames;
    out.initialized = out.initialized || r.hand.initialized;
    if (!r.hand.init_refusal.empty()) out.refusal = r.hand.init_refusal;
    out.limit_violations += r.limit_violations;
    for (const auto& f : r.fingers) out.out_of_workspace += f.out_of_workspace ? 1 : 0;
    if (r.scene.button.pressed) {
      ++out.press_frames;
      if (std::find(out.pressed_by.begin(), out.pressed_by.end(), r.scene.button.by) ==
          out.pressed_by.end())
        out.pressed_by.push_back(r.scene.button.by);
    }
    out.pinch_closed = out.pinch_closed || r.scene.pinch.closed;
    if (r.scene.pinch.distance_m >= 0)
      out.min_pinch_m = out.min_pinch_m < 0 ? r.scene.pinch.distance_m
                                            : std::min(out.min_pinch_m, r.scene.pinch.distance_m);
  }
  out.home = mapper.options().home;
  out.auto_home = mapper.auto_home();
  return out;
}

}  // namespace teleop::server::cli
