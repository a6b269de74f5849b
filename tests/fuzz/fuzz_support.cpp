#include "tests/fuzz/fuzz_support.h"

#include <unistd.h>

#include <boost/asio/post.hpp>
#include <cstdlib>
#include <fstream>
#include <future>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "server/api/services.h"

namespace teleop::fuzz {

namespace fs = std::filesystem;

namespace {

/// Whether a call may change the system (an unknown name counts as one).
bool IsMutating(const std::string& name) {
  const server::ServiceSpec* spec = server::ResolveService(name);
  return spec == nullptr || spec->role == server::Role::kOperator;
}

/// A relative path made only of ordinary segments (no "..", no root, not empty).
bool SafeRelative(const std::string& text) {
  if (text.empty() || text.find('\0') != std::string::npos) return false;
  const fs::path path(text);
  if (path.has_root_path()) return false;
  for (const auto& part : path) {
    if (part == ".." || part == ".") return false;
  }
  return true;
}

void WriteQuietImages(const fs::path& dir) {
  for (const char* side : {"left", "right"}) {
    fs::create_directories(dir / side);
    cv::Mat image(120, 160, CV_8UC1, cv::Scalar(200));
    cv::circle(image, {80, 60}, 10, cv::Scalar(20), cv::FILLED);
    cv::imwrite((dir / side / "000000.png").string(), image);
  }
  std::ofstream(dir / "frames.jsonl") << "{\"frame\":0,\"stamp_ns\":0}\n"
                                      << "{\"frame\":1,\"stamp_ns\":1000000000000000}\n";
}

}  // namespace

const fs::path& ScratchDir() {
  static const fs::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/bh4-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot create a scratch folder");
    return fs::path(pattern);
  }();
  return dir;
}

std::string WriteScratchFile(const std::string& name, std::string_view bytes) {
  const fs::path path = ScratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

GuardedController::GuardedController(server::app::TeleopSystem& system) : system_(system) {
  initial_config_ = system_.Call("config.get", nlohmann::json::object()).body;
  initial_source_ = system_.Call("source.get", nlohmann::json::object()).body.value("source", "");
}

server::ServiceResult GuardedController::Call(const std::string& name, const nlohmann::json& args) {
  nlohmann::json forwarded = args;
  if (name == "record.start" && args.is_object() && args.contains("dir") &&
      args["dir"].is_string()) {
    forwarded["dir"] = (ScratchDir() / "recording").string();
    fs::remove_all(ScratchDir() / "recording");
  }
  if ((name == "calibration.save" || name == "config.save") && args.is_object() &&
      args.contains("path") && args["path"].is_string()) {
    // A fixed file in the scratch folder, with the given extension (which the service checks).
    const std::string ext = fs::path(args["path"].get<std::string>()).extension().string();
    const std::string stem = name == "config.save" ? "config" : "saved";
    forwarded["path"] = (ScratchDir() / (stem + (ext.size() <= 6 ? ext : std::string()))).string();
  }
  if (name == "source.put" && args.is_object() && args.contains("source") &&
      args["source"].is_string()) {
    const std::string spec = args["source"];
    if (!spec.starts_with("images:") || !SafeRelative(spec.substr(7))) {
      return server::ServiceResult::Error(400, "fuzz_not_forwarded", "source kind not fuzzed");
    }
    forwarded["source"] = "images:" + (ScratchDir() / spec.substr(7)).string();
  }
  if (IsMutating(name)) dirty_ = true;
  server::ServiceResult result = system_.Call(name, forwarded);
  if (name == "record.start") system_.Call("record.stop", nlohmann::json::object());
  return result;
}

void GuardedController::Reset() {
  if (!dirty_) return;
  dirty_ = false;
  // config.put rebuilds a mapper (IK seeds): only when the config did change.
  if (system_.Call("config.get", nlohmann::json::object()).body != initial_config_) {
    system_.Call("config.put", initial_config_);
  }
  system_.Call("resume", nlohmann::json::object());
  system_.Call("clutch", {{"engaged", false}});
  system_.Call("record.stop", nlohmann::json::object());
  const auto source = system_.Call("source.get", nlohmann::json::object()).body.value("source", "");
  if (source != initial_source_) system_.Call("source.put", {{"source", initial_source_}});
}

FuzzServer::FuzzServer() {
  WriteQuietImages(ScratchDir() / "quiet");
  hub = std::make_shared<server::net::Hub>();
  server::app::SystemOptions options;
  options.source = "images:" + (ScratchDir() / "quiet").string();
  options.auto_init = false;
  options.call_timeout = std::chrono::seconds(30);
  options.solve_timeout = std::chrono::seconds(60);
  options.stale_after = std::chrono::hours(1);
  options.camera_rate_hz = 0;
  system = std::make_unique<server::app::TeleopSystem>(options, *hub);
  system->Start();
  controller = std::make_unique<GuardedController>(*system);
  server::net::ServerOptions server_options;
  server_options.token = kToken;
  server_options.worker_threads = 1;
  context = std::make_shared<server::net::ServerContext>(server_options, *controller, hub);
}

FuzzServer::~FuzzServer() { system->Stop(); }

void FuzzServer::DrainWorkers() {
  std::promise<void> done;
  auto future = done.get_future();
  boost::asio::post(context->workers, [&done] { done.set_value(); });
  future.wait();
}

FuzzServer& Server() {
  static FuzzServer* server = new FuzzServer();
  return *server;
}

std::vector<std::string> SplitInput(const uint8_t* data, size_t size, std::string_view separator) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t at = text.find(separator, start);
    if (at == std::string_view::npos) {
      parts.emplace_back(text.substr(start));
      return parts;
    }
    parts.emplace_back(text.substr(start, at - start));
    start = at + separator.size();
  }
}

}  // namespace teleop::fuzz
