#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/data_paths.h"
#include "mapping/scene.h"
#include "server/app/config.h"
#include "server/app/grasp_library.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"

namespace teleop::server::cli {
namespace {

constexpr const char* kUsage =
    "usage: bh4-teleop grasp evaluate --grasp FILE [--hand URDF] [--config FILE] [--json]";

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace

int RunGrasp(const std::vector<std::string>& words) {
  if (words.empty() || words[0] != "evaluate") throw std::invalid_argument(kUsage);
  const Args args(std::vector<std::string>(words.begin() + 1, words.end()),
                  {"grasp", "hand", "config"}, {"json"});
  const nlohmann::json record = app::LoadGraspRecord(args.Require("grasp"));
  const std::string urdf_path = args.Get("hand", common::DefaultUrdfPath().string());
  const app::TeleopConfig config =
      args.Has("config") ? app::LoadConfigFile(args.Get("config")) : app::DefaultConfig();
  const urdf::HandModel model = urdf::HandModel::FromFile(urdf_path, app::FingerSpecs(config));
  const auto collision = grasp::HandCollision::FromFile(urdf_path, model);
  for (const std::string& skipped : collision->skipped_meshes())
    std::cerr << "warning: " << skipped << " (left out of the contacts)\n";
  // The configuration's first object, placed on this hand as `serve` places it; without one,
  // the object saved with the grasp.
  std::optional<grasp::Object> configured;
  if (!config.scene.objects.empty()) {
    const mapping::MapperOptions options = app::MapperOptionsFor(config, model);
    configured = mapping::Scene(model, options.scene, options.home).geometry()->objects.front();
  }
  const app::GraspEvaluation result =
      app::EvaluateGraspRecord(record, model, collision, configured ? &*configured : nullptr);
  const bool same_hand = record.value("hand", nlohmann::json::object()).value("urdf_fnv1a64", "") ==
                         app::UrdfHash(ReadText(urdf_path));
  const nlohmann::json saved = record.value("quality", nlohmann::json::object());
  const grasp::GraspQuality& q = result.quality;
  if (args.Has("json")) {
    std::cout << nlohmann::json{{"name", record.value("name", "")},
                                {"hand", model.name()},
                                {"same_hand", same_hand},
                                {"object_from", configured ? "config" : "grasp"},
                                {"contacts", result.contacts},
                                {"force_closure", q.force_closure},
                                {"epsilon", q.epsilon},
                                {"volume", q.volume},
                                {"saved", saved}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << "grasp '" << record.value("name", "") << "' on hand '" << model.name() << "' ("
            << (same_hand ? "the URDF it was saved with"
                          : "a different URDF than it was saved with")
            << ")\nobject: "
            << (configured ? configured->name + " from " + args.Get("config")
                           : record["object"].value("name", "") + " saved with the grasp")
            << "\ncontacts: " << result.contacts
            << "\nforce_closure: " << (q.force_closure ? "true" : "false")
            << "\nepsilon: " << Number(q.epsilon) << "\nvolume: " << Number(q.volume)
            << "\nsaved: force_closure " << (saved.value("force_closure", false) ? "true" : "false")
            << ", epsilon " << Number(saved.value("epsilon", 0.0)) << "\n";
  return 0;
}

}  // namespace teleop::server::cli
