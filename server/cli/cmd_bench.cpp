#include <algorithm>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/bench/bench.h"
#include "server/bench/bench_network.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"

namespace teleop::server::cli {

namespace {

std::string CpuModel() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

void PrintTable(const nlohmann::json& figures) {
  size_t width = 0;
  for (const auto& [key, value] : figures.items()) width = std::max(width, key.size());
  for (const auto& [key, value] : figures.items()) {
    std::cout << "  " << key;
    for (size_t i = key.size(); i < width + 2; ++i) std::cout << ' ';
    std::cout << (value.is_null() ? std::string("null (not measured yet)") : value.dump()) << "\n";
  }
}

}  // namespace

int RunBench(const std::vector<std::string>& words) {
  const Args args(words, {"soak", "observers", "ws-clients", "port", "ws-write"},
                  {"json", "accuracy", "network", "grasp", "ik"});
  if (args.Has("ws-clients"))
    return bench::RunBenchClients(static_cast<unsigned short>(args.GetInt("port", 0)),
                                  args.GetInt("ws-clients", 1));
  nlohmann::json figures;
  figures["machine"] = {{"cpu", CpuModel()}, {"cores", std::thread::hardware_concurrency()}};
  if (args.Has("soak")) {
    figures.update(bench::RunSoak(args.GetDouble("soak", 600.0), args.GetInt("observers", 200)));
  } else if (args.Has("accuracy")) {
    figures.update(bench::BenchAccuracy());
  } else if (args.Has("ik")) {
    figures.update(bench::BenchIk());
  } else if (args.Has("grasp")) {
    figures.update(bench::BenchGrasp());
  } else if (args.Has("network")) {
    // --ws-write direct|beast: the WebSocket write path (ServerOptions::ws_direct_send).
    const std::string path = args.Get("ws-write", "default");
    if (path != "default" && path != "direct" && path != "beast")
      throw std::invalid_argument("--ws-write: 'direct' or 'beast', not '" + path + "'");
    figures.update(path == "default" ? bench::BenchNetwork()
                                     : bench::BenchNetwork(path == "direct"));
  } else {
    figures.update(bench::BenchIk());
    figures.update(bench::BenchGrasp());
    figures.update(bench::BenchVision());
    figures.update(bench::BenchNetwork());
  }
  if (args.Has("json")) {
    std::cout << figures.dump() << "\n";
  } else {
    std::cout << "bh4-teleop bench on " << figures["machine"]["cpu"].get<std::string>() << " ("
              << figures["machine"]["cores"] << " cores)\n";
    nlohmann::json rest = figures;
    rest.erase("machine");
    PrintTable(rest);
  }
  return 0;
}

}  // namespace teleop::server::cli
