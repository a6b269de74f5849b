#include "vision/fingertip.h"

namespace teleop::vision {

std::vector<FingerMarker> DefaultFingerMarkers() {
  return {{"thumb", 3}, {"index", 4}, {"middle", 5}, {"ring", 6}};
}

const char* MarkerRefusalName(MarkerRefusal refusal) {
  switch (refusal) {
    case MarkerRefusal::kNotOnPatch:
      return "not on a white patch";
    case MarkerRefusal::kOccluded:
      return "occluded";
    case MarkerRefusal::kNotPolygon:
      return "not a polygon";
  }
  return "refused";
}

}  // namespace teleop::vision
