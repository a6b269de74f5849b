#pragma once

#include <string>
#include <vector>

namespace teleop::server::cli {

/// Each subcommand of DESIGN.md §5: takes the words after its name, returns the exit
/// code. Errors are thrown (std::exception) and turned into one stderr line by main.
int RunServe(const std::vector<std::string>& words);
int RunCalibrate(const std::vector<std::string>& words);
int RunTrack(const std::vector<std::string>& words);
int RunRender(const std::vector<std::string>& words);
int RunMarkers(const std::vector<std::string>& words);
int RunBench(const std::vector<std::string>& words);
int RunCert(const std::vector<std::string>& words);
/// `hand check --hand URDF [--config FILE]`: the fingers, palm frame and tasks of a hand
/// under a configuration, and each problem with the key that fixes it (exit 1 if any).
int RunHand(const std::vector<std::string>& words);
/// `grasp evaluate --grasp FILE [--hand URDF] [--config FILE] [--json]`: the quality of a saved
/// grasp on a hand and object (the config's first object, else the saved one), no server.
int RunGrasp(const std::vector<std::string>& words);

}  // namespace teleop::server::cli
