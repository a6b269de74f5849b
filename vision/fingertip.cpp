#include "vision/fingertip.h"

namespace teleop::vision {

std::vector<FingerMarker> DefaultFingerMarkers() {
  return {{"thumb", 3}, {"index", 4}, {"middle", 5}, {"ring", 6}};
}

}  // namespace teleop::vision
