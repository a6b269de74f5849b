#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "mapping/ik.h"
#include "mapping/palm_frame.h"
#include "mapping/pinch_assist.h"
#include "mapping/scene.h"
#include "mapping/teleop_mapper.h"
#include "server/app/config.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "urdf/hand_model.h"

namespace teleop::server::cli {
namespace {

constexpr int kWorkspaceSamples = 3000;
constexpr const char* kFingerNames[] = {"thumb", "index", "middle", "ring", "little"};

/// The problems found, each naming the configuration key that fixes it.
struct Report {
  std::vector<std::string> problems;
  void Problem(const std::string& key, const std::string& what) {
    problems.push_back(key + ": " + what);
  }
};

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[160];
  std::snprintf(text, sizeof text, format, a, b, c);
  return text;
}

std::string JointNames(const urdf::HandModel& model, const std::vector<int>& variables) {
  std::string out;
  for (int v : variables) {
    out += (out.empty() ? "" : ", ") + model.joints()[model.independent_joints()[v]].name;
  }
  return out.empty() ? "-" : out;
}

/// Mimic rules of the joints on a finger's chain.
std::string MimicRules(const urdf::HandModel& model, const urdf::Finger& finger) {
  std::string out;
  for (int j : finger.chain) {
    const urdf::Joint& joint = model.joints()[j];
    if (!joint.mimic) continue;
    out += (out.empty() ? "" : "; ") + joint.name + " = " + Format("%g", joint.mimic->multiplier) +
           " x " + model.joints()[joint.mimic->source].name + Format(" + %g", joint.mimic->offset);
  }
  return out.empty() ? "-" : out;
}

/// Prints a finger table built from the URDF's leaf links (names to be checked by the user).
void SuggestFingerTable(const std::vector<std::string>& leaves) {
  std::cout << "suggested finger table (leaf links of the URDF, in document order: check which "
               "is which finger and fix the order):\n{\"fingers\": {";
  for (size_t i = 0; i < leaves.size() && i < 5; ++i) {
    std::cout << (i ? ",\n             " : "") << "\"" << kFingerNames[i] << "\": {\"tip_link\": \""
              << leaves[i] << "\"}";
  }
  std::cout << "}}\n";
}

/// Fingertips (palm frame, m) at seeded random samples of the chain's joint bounds.
std::vector<Eigen::Vector3d> SampleTips(const mapping::FingerChain& chain) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> tips;
  for (int s = 0; s < kWorkspaceSamples; ++s) {
    mapping::FingerVector q(chain.size());
    for (int k = 0; k < chain.size(); ++k) {
      const double lo = std::isfinite(chain.lower()[k]) ? chain.lower()[k] : -M_PI;
      const double hi = std::isfinite(chain.upper()[k]) ? chain.upper()[k] : M_PI;
      q[k] = lo + unit(rng) * (hi - lo);
    }
    tips.push_back(chain.Tip(q, nullptr));
  }
  return tips;
}

/// Axis-aligned extent of the finger's sampled tips (m).
Eigen::Vector3d WorkspaceSize(const mapping::FingerChain& chain) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  for (const Eigen::Vector3d& tip : SampleTips(chain)) {
    low = low.cwiseMin(tip);
    high = high.cwiseMax(tip);
  }
  return high - low;
}

void CheckPalm(const urdf::HandModel& model, const mapping::MapperOptions& options,
               const Eigen::VectorXd& full, Report& report) {
  // Human fingers point along +x of the human palm frame; R_RH must turn that into the
  // direction the robot's fingers point (palm root to tips, at home).
  Eigen::Vector3d pointing = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < model.fingers().size(); ++f) {
    if (model.fingers()[f].name != "thumb") pointing += model.TipInPalm(static_cast<int>(f), full);
  }
  if (pointing.norm() < 1e-9) return;
  pointing.normalize();
  const Eigen::Vector3d mapped = options.robot_from_human * Eigen::Vector3d::UnitX();
  const double angle = std::acos(std::clamp(pointing.dot(mapped), -1.0, 1.0));
  std::cout << "fingers point along "
            << Format("[%.2f, %.2f, %.2f]", pointing.x(), pointing.y(), pointing.z())
            << " in the robot palm frame; R_RH maps the human +x there"
            << Format(" with %.0f deg error\n", angle * 180.0 / M_PI);
  if (angle > M_PI / 4) {
    // The rotation read off the model: fingers' direction for x, the knuckle line toward
    // the thumb for y.
    const Eigen::Vector3d rpy =
        mapping::RpyFromRotation(mapping::RobotFromHumanOf(model, options.home));
    report.Problem("palm.R_RH",
                   "maps the human fingers' direction (+x) to " +
                       Format("[%.2f, %.2f, %.2f]", mapped.x(), mapped.y(), mapped.z()) + ", " +
                       Format("%.0f deg", angle * 180.0 / M_PI) +
                       " from where the robot's fingers point; choose R_RH so that "
                       "R_RH * [1,0,0] is that direction, e.g. read off the hand: " +
                       Format("{\"rpy\": [%.4f, %.4f, %.4f]}", rpy[0], rpy[1], rpy[2]));
  }
}

/// Whether the pinch fingers meet at their midpoint and the button finger presses, from home.
void CheckTasks(const urdf::HandModel& model, const mapping::MapperOptions& options,
                Report& report) {
  mapping::HandIk ik(model, options.ik);
  mapping::SceneOptions scene_options = options.scene;
  if (options.auto_home && !scene_options.button.push_axis)  // as the mapper places it
    scene_options.button.push_axis = options.robot_from_human * -Eigen::Vector3d::UnitZ();
  const mapping::Scene scene(model, scene_options, options.home);
  const Eigen::VectorXd full = model.FullPositions(options.home);
  const int a = model.FingerIndex(options.scene.pinch.finger_a);
  const int b = model.FingerIndex(options.scene.pinch.finger_b);
  if (a >= 0 && b >= 0) {
    // Closest approach of the two fingertips over samples of their joint bounds.
    const std::vector<Eigen::Vector3d> tips_a = SampleTips(ik.chain(a)),
                                       tips_b = SampleTips(ik.chain(b));
    double closest = INFINITY;
    for (const auto& p : tips_a)
      for (const auto& q : tips_b) closest = std::min(closest, (p - q).squaredNorm());
    closest = std::sqrt(closest);
    const double home_apart = (model.TipInPalm(a, full) - model.TipInPalm(b, full)).norm();
    const bool ok = closest < options.scene.pinch.threshold_m;
    std::cout << "pinch " << options.scene.pinch.finger_a << "-" << options.scene.pinch.finger_b
              << Format(
                     ": %.1f mm apart at home; the workspaces come within %.1f mm "
                     "(threshold %.1f mm): ",
                     home_apart * 1e3, closest * 1e3, options.scene.pinch.threshold_m * 1e3)
              << (ok ? "reachable" : "NOT reachable") << "\n";
    if (!ok)
      report.Problem(
          "fingers." + options.scene.pinch.finger_b + ".tip_link",
          "the pinch fingers can never meet; check the tip links or scene.pinch.fingers");
    if (options.auto_home && a != b) {
      // robot.home "auto" draws the closing pinch targets to a point both tips reach.
      mapping::PinchAssist assist(model, a, b, options.ik, options.auto_home_options.pinch_gap_m);
      const Eigen::Vector3d meet = assist.MeetingPoint(
          0.5 * (model.TipInPalm(a, full) + model.TipInPalm(b, full)), options.home);
      double miss = 0.0;
      for (int f : {a, b}) {
        Eigen::VectorXd q = options.home;
        miss = std::max(miss, ik.SolveFinger(f, meet, q).error_m);
      }
      std::cout << "pinch assist (robot.home \"auto\"): the closing pinch targets are drawn to "
                << Format("[%.1f, %.1f, %.1f] mm", meet.x() * 1e3, meet.y() * 1e3, meet.z() * 1e3)
                << Format(", which both tips reach within %.1f mm\n", miss * 1e3);
    }
  }
  const int button = model.FingerIndex(options.scene.button.finger);
  if (button >= 0) {
    if (options.auto_home && !options.scene.button.push_axis) {
      const Eigen::Vector3d& axis = *scene_options.button.push_axis;
      std::cout << "button (robot.home \"auto\"): pushed along the mapped press R_RH * [0,0,-1] = "
                << Format("[%.2f, %.2f, %.2f]", axis.x(), axis.y(), axis.z()) << "\n";
    }
    const mapping::ButtonGeometry& g = scene.button();
    const Eigen::Vector3d pressed = g.top_center_m + g.push_axis * (g.threshold_m + 0.001);
    Eigen::VectorXd q = options.home;
    const mapping::FingerIkResult r = ik.SolveFinger(button, pressed, q);
    const bool ok = r.error_m < 0.001;
    std::cout << "button (" << options.scene.button.finger << "): pressing it from home "
              << (ok ? "is reachable" : Format("misses by %.1f mm", r.error_m * 1e3)) << "\n";
    if (!ok)
      report.Problem("scene.button.push_axis", "the button finger cannot push along " +
                                                   Format("[%.2f, %.2f, %.2f]", g.push_axis.x(),
                                                          g.push_axis.y(), g.push_axis.z()) +
                                                   " from home; set the push axis or robot.home");
  }
}

}  // namespace

int RunHand(const std::vector<std::string>& words) {
  if (words.empty() || words[0] != "check")
    throw std::invalid_argument("usage: bh4-teleop hand check --hand URDF [--config FILE]");
  const Args args(std::vector<std::string>(words.begin() + 1, words.end()), {"hand", "config"});
  const std::string path = args.Require("hand");
  const app::TeleopConfig config =
      args.Has("config") ? app::LoadConfigFile(args.Get("config")) : app::DefaultConfig();
  const std::string config_name = args.Has("config") ? args.Get("config") : "the default config";
  urdf::HandModel model;
  try {
    model = urdf::HandModel::FromFile(path, app::FingerSpecs(config));
  } catch (const urdf::FingerTableError& e) {
    std::cout << "problem (" << config_name << "): " << e.what() << "\n";
    SuggestFingerTable(e.leaf_links());
    return 1;
  }
  Report report;
  std::cout << "hand '" << model.name() << "': robot palm frame R = root link '"
            << model.links()[model.root_link()].name << "', " << model.independent_joints().size()
            << " independent joints\n";
  mapping::MapperOptions options;
  try {
    options = app::MapperOptionsFor(config, model);
    const mapping::TeleopMapper mapper(model, options);  // validates like serve and track do
    options = mapper.options();
  } catch (const std::invalid_argument& e) {
    std::cout << "problem: " << e.what() << "\n";
    return 1;
  }
  mapping::IkOptions sample_free = options.ik;
  sample_free.seed_samples = 0;
  const mapping::HandIk ik(model, sample_free);
  const Eigen::VectorXd full = model.FullPositions(options.home);
  for (size_t f = 0; f < model.fingers().size(); ++f) {
    const urdf::Finger& finger = model.fingers()[f];
    const std::vector<int> owned = model.OwnedVariables(static_cast<int>(f));
    std::vector<int> shared;
    for (int v : finger.variables) {
      if (!std::binary_search(owned.begin(), owned.end(), v)) shared.push_back(v);
    }
    const double length = model.FingerLength(static_cast<int>(f));
    const auto& m = options.fingers[f];
    const Eigen::Vector3d size = WorkspaceSize(ik.chain(static_cast<int>(f)));
    std::cout << "finger " << finger.name << ": tip link '" << model.links()[finger.tip_link].name
              << "', owns " << JointNames(model, owned) << "; shared " << JointNames(model, shared)
              << "; mimic " << MimicRules(model, finger)
              << Format("; length %.1f mm, k %.2f", length * 1e3,
                        m.k ? *m.k : length / m.human_length_m)
              << Format("; workspace %.0f x %.0f x %.0f mm", size.x() * 1e3, size.y() * 1e3,
                        size.z() * 1e3)
              << (m.follow >= 0 ? "; follows " + model.fingers()[m.follow].name
                                : (m.marker ? "" : "; no marker: holds"))
              << "\n";
    if (!shared.empty() && options.ik.locked_variables.empty())
      std::cout << "  (shared joints are solved once for all fingers on them; "
                   "robot.locked_joints holds them at home instead)\n";
  }
  CheckPalm(model, options, full, report);
  CheckTasks(model, options, report);
  if (options.auto_home)
    std::cout << "robot.home: \"auto\": the start pose is chosen at each initialization from the "
                 "operator's start pose (the checks above use the URDF home)\n";
  for (const auto& p : report.problems) std::cout << "problem: " << p << "\n";
  std::cout << (report.problems.empty()
                    ? "hand check: no problems\n"
                    : "hand check: " + std::to_string(report.problems.size()) + " problem(s)\n");
  return report.problems.empty() ? 0 : 1;
}

}  // namespace teleop::server::cli
