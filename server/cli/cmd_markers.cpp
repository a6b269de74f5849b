#include <iostream>

#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "vision/marker_sheet.h"

namespace teleop::server::cli {

int RunMarkers(const std::vector<std::string>& words) {
  const Args args(words, {"output"});
  const std::string path = args.Require("output");
  const vision::MarkerSheetOptions options;
  vision::WriteMarkerSheet(path, options);
  std::cout << "wrote " << path << ": A4 landscape sheet, print at 100% (PNG at " << options.dpi
            << " dpi): calibration board " << options.board.cols << "x" << options.board.rows
            << " inner corners with " << options.board.square_m * 1000 << " mm squares, and the markers";
  for (const auto& m : options.markers) std::cout << " " << m.finger << "=" << m.edges;
  std::cout << " (polygon circumradius " << options.geometry.polygon_circumradius_m * 1000 << " mm on a "
            << options.geometry.patch_diameter_m * 1000 << " mm white patch)\n";
  return 0;
}

}  // namespace teleop::server::cli
