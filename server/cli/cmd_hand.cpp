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
#include "mapping/teleop_mapper.h"
#include "server/app/config.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/hand_rehearsal.h"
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

/// The name of independent joint `variable`.
const std::string& JointName(const urdf::HandModel& model, int variable) {
  return model
      .joints()[static_cast<size_t>(model.independent_joints()[static_cast<size_t>(variable)])]
      .name;
}

std::string JointNames(const urdf::HandModel& model, const std::vector<int>& variables) {
  std::string out;
  for (int v : variables) out += (out.empty() ? "" : ", ") + JointName(model, v);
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
  size_t i = 0;
  for (; i < leaves.size() && i < 5; ++i) {
    std::cout << (i ? ",\n             " : "") << "\"" << kFingerNames[i] << "\": {\"tip_link\": \""
              << leaves[i] << "\"}";
  }
  // A default finger the hand has no leaf for is removed, so the table works as printed.
  for (; i < urdf::HandModel::DefaultFingers().size(); ++i)
    std::cout << (i ? ",\n             " : "") << "\"" << kFingerNames[i] << "\": null";
  std::cout << "}}\n";
}

/// Independent positions drawn uniformly inside the bounds (±pi where unbounded).
Eigen::VectorXd RandomPose(const urdf::HandModel& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.independent_bounds().size()));
  for (Eigen::Index v = 0; v < q.size(); ++v) {
    const urdf::IndependentBounds& b = model.independent_bounds()[static_cast<size_t>(v)];
    const double lo = std::isfinite(b.lower) ? b.lower : -M_PI;
    const double hi = std::isfinite(b.upper) ? b.upper : M_PI;
    q[v] = lo + unit(rng) * (hi - lo);
  }
  return q;
}

/// A joint of its own that does not move a finger's tip (the tip point lies on its axis) means
/// the tip link is a phalanx whose origin is that joint, not a fingertip: the point is missing.
void CheckTipMoves(const urdf::HandModel& model, int finger, const std::vector<int>& owned,
                   const Eigen::VectorXd& full, Report& report) {
  const urdf::Finger& f = model.fingers()[static_cast<size_t>(finger)];
  // A joint that moves the tip somewhere: at home, or at one of a few seeded poses in the
  // bounds (a straight finger's tip can lie on a joint's axis at one pose, a singularity; a
  // phalanx's origin lies on its own joint's axis at every pose).
  std::vector<bool> moves(f.variables.size(), false);
  std::mt19937 rng(11);
  for (int pose = 0; pose < 6; ++pose) {
    Eigen::Matrix3Xd jacobian;
    model.TipJacobian(finger, pose == 0 ? full : model.FullPositions(RandomPose(model, rng)),
                      &jacobian);
    for (size_t c = 0; c < f.variables.size(); ++c)
      moves[c] = moves[c] || jacobian.col(static_cast<Eigen::Index>(c)).norm() > 1e-4;  // m/rad
  }
  for (size_t c = 0; c < f.variables.size(); ++c) {
    if (moves[c] || !std::binary_search(owned.begin(), owned.end(), f.variables[c])) continue;
    const std::string& link = model.links()[static_cast<size_t>(f.tip_link)].name;
    report.Problem("fingers." + f.name + ".tip_offset_m",
                   "joint '" + JointName(model, f.variables[c]) +
                       "' does not move the tip: the tip point (the origin of '" + link +
                       "' plus tip_offset_m) lies on its axis, so '" + link +
                       "' is a phalanx, not a fingertip; set tip_offset_m to the fingertip's "
                       "point in '" +
                       link + "'s frame (m), e.g. the far end of its geometry");
  }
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

/// Whether R_RH maps the human fingers' direction within 45 deg of the robot's.
bool CheckPalm(const urdf::HandModel& model, const mapping::MapperOptions& options,
               Report& report) {
  // Human fingers point along +x of the human palm frame, read off the operator's spread
  // hand; R_RH must turn that into the direction the robot's open fingers point (palm root
  // to tips at the URDF's zero pose), whatever robot.home the run starts from: a home with
  // the fingers bent (the README's Allegro) points elsewhere and is no reason to turn R_RH.
  const Eigen::VectorXd open = model.HomePositions();
  const Eigen::VectorXd full = model.FullPositions(open);
  Eigen::Vector3d pointing = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < model.fingers().size(); ++f) {
    if (model.fingers()[f].name != "thumb") pointing += model.TipInPalm(static_cast<int>(f), full);
  }
  if (pointing.norm() < 1e-9) return true;
  pointing.normalize();
  const Eigen::Vector3d mapped = options.robot_from_human * Eigen::Vector3d::UnitX();
  const double angle = std::acos(std::clamp(pointing.dot(mapped), -1.0, 1.0));
  std::cout << "fingers point along "
            << Format("[%.2f, %.2f, %.2f]", pointing.x(), pointing.y(), pointing.z())
            << " in the robot palm frame (the open hand); R_RH maps the human +x there"
            << Format(" with %.0f deg error\n", angle * 180.0 / M_PI);
  if (angle > M_PI / 4) {
    // The rotation read off the model: fingers' direction for x, the knuckle line toward
    // the thumb for y.
    const Eigen::Vector3d rpy = mapping::RpyFromRotation(mapping::RobotFromHumanOf(model, open));
    report.Problem("palm.R_RH",
                   "maps the human fingers' direction (+x) to " +
                       Format("[%.2f, %.2f, %.2f]", mapped.x(), mapped.y(), mapped.z()) + ", " +
                       Format("%.0f deg", angle * 180.0 / M_PI) +
                       " from where the robot's fingers point; choose R_RH so that "
                       "R_RH * [1,0,0] is that direction, e.g. read off the hand: " +
                       Format("{\"rpy\": [%.4f, %.4f, %.4f]}", rpy[0], rpy[1], rpy[2]));
    return false;
  }
  return true;
}

/// Whether the pinch fingers' workspaces come within the threshold at all (any start pose).
void CheckPinchReach(const urdf::HandModel& model, const mapping::MapperOptions& options,
                     Report& report) {
  const int a = model.FingerIndex(options.scene.pinch.finger_a);
  const int b = model.FingerIndex(options.scene.pinch.finger_b);
  if (a < 0 || b < 0) return;
  const mapping::HandIk ik(model, options.ik);
  // Closest approach of the two fingertips over samples of their joint bounds.
  const std::vector<Eigen::Vector3d> tips_a = SampleTips(ik.chain(a)),
                                     tips_b = SampleTips(ik.chain(b));
  double closest = INFINITY;
  for (const auto& p : tips_a)
    for (const auto& q : tips_b) closest = std::min(closest, (p - q).squaredNorm());
  closest = std::sqrt(closest);
  const Eigen::VectorXd full = model.FullPositions(options.home);
  const double home_apart = (model.TipInPalm(a, full) - model.TipInPalm(b, full)).norm();
  const bool ok = closest < options.scene.pinch.threshold_m;
  std::cout << "pinch " << options.scene.pinch.finger_a << "-" << options.scene.pinch.finger_b
            << Format(
                   ": %.1f mm apart at the URDF or configured home; the workspaces come within "
                   "%.1f mm (threshold %.1f mm): ",
                   home_apart * 1e3, closest * 1e3, options.scene.pinch.threshold_m * 1e3)
            << (ok ? "reachable" : "NOT reachable") << "\n";
  if (!ok)
    report.Problem("fingers." + options.scene.pinch.finger_b + ".tip_link",
                   "the pinch fingers can never meet; check the tip links or scene.pinch.fingers");
}

std::string JointValues(const urdf::HandModel& model, const Eigen::VectorXd& q) {
  std::string out;
  for (size_t v = 0; v < model.independent_joints().size(); ++v)
    out += (out.empty() ? "\"" : ", \"") + model.joints()[model.independent_joints()[v]].name +
           Format("\": %.3f", q[static_cast<Eigen::Index>(v)]);
  return "{" + out + "}";
}

/// The key that fixes a task the rehearsal failed: R_RH first, then the start pose.
std::string FixKey(const mapping::MapperOptions& options, bool palm_ok, const std::string& key,
                   std::string& what) {
  if (!palm_ok) {
    what += "; fix palm.R_RH first (above)";
    return "palm.R_RH";
  }
  if (!options.auto_home) {
    what += "; set robot.home to \"auto\" (the start pose is then chosen for these motions)";
    return "robot.home";
  }
  return key;
}

/// Plays the synthetic pinch and button press through the mapper, from the start pose the
/// run will use (robot.home "auto": the pose it chooses for the synthetic operator).
void CheckTasks(const urdf::HandModel& model, const mapping::MapperOptions& options,
                const std::vector<vision::FingerMarker>& markers, bool palm_ok, Report& report) {
  const Rehearsal pinch = Rehearse(model, options, markers, "pinch");
  const Rehearsal press = Rehearse(model, options, markers, "button-press");
  std::cout << "rehearsal: the synthetic operator's ground-truth fingertips through the mapper, "
            << (options.auto_home ? "from the pose robot.home \"auto\" chooses"
                                  : "from the configured robot.home")
            << " (what track --source synthetic:pinch and synthetic:button-press get)\n";
  if (options.auto_home && pinch.initialized)
    std::cout << "robot.home \"auto\" chose " << JointValues(model, pinch.home) << "\n";
  for (const Rehearsal* r : {&pinch, &press}) {
    if (r->initialized) continue;
    report.Problem("init", "synthetic:" + r->scenario + " did not initialize (" + r->refusal +
                               "); give each finger with a marker a marker_edges");
    return;
  }
  const double threshold = options.scene.pinch.threshold_m;
  std::cout << "pinch (synthetic:pinch): closest " << Format("%.1f mm", pinch.min_pinch_m * 1e3)
            << Format(" (threshold %.1f mm): ", threshold * 1e3)
            << (pinch.pinch_closed ? "closes" : "does NOT close")
            << "; joint limit violations: " << pinch.limit_violations << "\n";
  const std::string& finger = options.scene.button.finger;
  const bool pressed =
      std::find(press.pressed_by.begin(), press.pressed_by.end(), finger) != press.pressed_by.end();
  std::cout << "button (synthetic:button-press): "
            << (pressed ? "pressed by " + finger + " in " + std::to_string(press.press_frames) +
                              " frames"
                        : "NOT pressed by " + finger)
            << "; joint limit violations: " << press.limit_violations << "\n";
  if (!pinch.pinch_closed) {
    std::string what = Format("the synthetic pinch stays %.1f mm apart", pinch.min_pinch_m * 1e3);
    const std::string key = FixKey(options, palm_ok, "scene.pinch.threshold_m", what);
    if (key == "scene.pinch.threshold_m")
      what += "; if the hand's tips cannot come closer (fingers that curl in parallel planes), " +
              Format("raise the threshold above %.1f mm", pinch.min_pinch_m * 1e3) +
              ", or pinch with other fingers (scene.pinch.fingers)";
    report.Problem(key, what);
  }
  if (!pressed) {
    std::string what = "the synthetic press does not push the button with the " + finger;
    const std::string key = FixKey(options, palm_ok, "scene.button.push_axis", what);
    if (key == "scene.button.push_axis")
      what += "; set the direction the finger can push along (robot palm frame)";
    report.Problem(key, what);
  }
  if (pinch.limit_violations + press.limit_violations > 0)
    report.Problem("safety.velocity_scale",
                   std::to_string(pinch.limit_violations + press.limit_violations) +
                       " joint limit violations in the rehearsal");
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
              << "'"
              << (finger.tip_offset.isZero()
                      ? std::string()
                      : Format(" + [%.1f, %.1f, %.1f] mm", finger.tip_offset.x() * 1e3,
                               finger.tip_offset.y() * 1e3, finger.tip_offset.z() * 1e3))
              << ", owns " << JointNames(model, owned) << "; shared " << JointNames(model, shared)
              << "; mimic " << MimicRules(model, finger)
              << Format("; length %.1f mm, k %.2f", length * 1e3,
                        m.k ? *m.k : length / m.human_length_m)
              << Format("; workspace %.0f x %.0f x %.0f mm", size.x() * 1e3, size.y() * 1e3,
                        size.z() * 1e3)
              << (m.follow >= 0 ? "; follows " + model.fingers()[m.follow].name
                                : (m.marker ? "" : "; no marker: holds"))
              << "\n";
    CheckTipMoves(model, static_cast<int>(f), owned, full, report);
    if (!shared.empty() && options.ik.locked_variables.empty())
      std::cout << "  (shared joints are solved once for all fingers on them; "
                   "robot.locked_joints holds them at home instead)\n";
  }
  const bool palm_ok = CheckPalm(model, options, report);
  CheckPinchReach(model, options, report);
  CheckTasks(model, options, app::FingerMarkers(config), palm_ok, report);
  for (const auto& p : report.problems) std::cout << "problem: " << p << "\n";
  std::cout << (report.problems.empty()
                    ? "hand check: no problems\n"
                    : "hand check: " + std::to_string(report.problems.size()) + " problem(s)\n");
  return report.problems.empty() ? 0 : 1;
}

}  // namespace teleop::server::cli
