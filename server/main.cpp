#include <exception>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "server/commands.h"

namespace {

constexpr const char* kUsage =
    "usage: bh4-teleop <command> [options]\n"
    "commands:\n"
    "  serve      [--source SRC] [--calibration FILE] [--hand URDF] [--config FILE]\n"
    "             [--bind 127.0.0.1] [--port 8080] [--token TOKEN] [--record DIR]\n"
    "  calibrate  --left GLOB --right GLOB --board COLSxROWS --square METRES --output FILE\n"
    "  track      --source SRC [--calibration FILE] [--hand URDF] [--config FILE] [--output "
    "FILE.jsonl]\n"
    "  render     --scenario NAME [--frames N] [--size WxH] --output DIR\n"
    "  markers    --output FILE\n"
    "  bench      [--json] [--accuracy | --network]\n";

}  // namespace

int main(int argc, char** argv) {
  namespace ts = teleop::server;
  const std::map<std::string, std::function<int(const std::vector<std::string>&)>> commands = {
      {"serve", ts::RunServe},   {"calibrate", ts::RunCalibrate}, {"track", ts::RunTrack},
      {"render", ts::RunRender}, {"markers", ts::RunMarkers},     {"bench", ts::RunBench},
  };
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const auto it = commands.find(argv[1]);
  if (it == commands.end()) {
    std::cerr << "bh4-teleop: unknown command '" << argv[1] << "'\n" << kUsage;
    return 2;
  }
  try {
    return it->second(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const std::exception& e) {
    std::cerr << "bh4-teleop " << argv[1] << ": " << e.what() << "\n";
    return 1;
  }
}
