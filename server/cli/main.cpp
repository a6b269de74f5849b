#include <sys/resource.h>

#include <algorithm>
#include <exception>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "server/cli/commands.h"
#include "vision/opencv_threads.h"

namespace {

constexpr const char* kUsage =
    "usage: bh4-teleop <command> [options]\n"
    "commands:\n"
    "  serve      [--source SRC] [--calibration FILE] [--hand URDF] [--config FILE]\n"
    "             [--bind 127.0.0.1] [--port 8080] [--token TOKEN] [--record DIR [--record-mcap]]\n"
    "             [--tls-cert FILE --tls-key FILE | --allow-plaintext] [--observers open|token]\n"
    "             [--grasps DIR] [--robot udp:HOST:PORT | foxglove:WS_URL/TOPIC | "
    "rosbridge:WS_URL/TOPIC]\n"
    "  calibrate  --left GLOB --right GLOB --board COLSxROWS --square METRES --output FILE "
    "[--distance M]\n"
    "  track      --source SRC [--calibration FILE] [--hand URDF] [--config FILE] [--output "
    "FILE.jsonl]\n"
    "  render     --scenario NAME [--frames N] [--size WxH] [--skew-ms S] [--exposure-ms E]\n"
    "             --output DIR\n"
    "  markers    --output FILE\n"
    "  bench      [--json] [--accuracy | --network [--ws-write direct|beast] | --grasp | --ik]\n"
    "  cert       --output DIR [--host NAME]... [--days 365]\n"
    "  hand check --hand URDF [--config FILE]\n"
    "  grasp evaluate --grasp FILE [--hand URDF] [--config FILE] [--json]\n";

/// Raises the soft limit of open descriptors towards the hard one (at most 65536): every
/// WebSocket client holds two of the server's (its socket and the copy that sends off the
/// strand), and Debian's soft default of 1024 would cap the server near 500 clients.
void RaiseOpenFileLimit() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  const rlim_t want = std::min<rlim_t>(limit.rlim_max, 65536);
  if (limit.rlim_cur >= want) return;
  limit.rlim_cur = want;
  ::setrlimit(RLIMIT_NOFILE, &limit);
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = teleop::server::cli;
  RaiseOpenFileLimit();
  teleop::vision::ApplyOpenCvThreadsFromEnvironment();
  const std::map<std::string, std::function<int(const std::vector<std::string>&)>> commands = {
      {"serve", cli::RunServe},   {"calibrate", cli::RunCalibrate}, {"track", cli::RunTrack},
      {"render", cli::RunRender}, {"markers", cli::RunMarkers},     {"bench", cli::RunBench},
      {"cert", cli::RunCert},     {"hand", cli::RunHand},           {"grasp", cli::RunGrasp},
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
