#include "mapping/auto_home.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "mapping/ik.h"
#include "mapping/pinch_assist.h"

namespace teleop::mapping {
namespace {

// Weights of the cost terms (all in metres): a pinch left open or a press that falls short
// counts more than the same miss of one free motion, since those are the tasks. The pinch is
// scored as robot.home "auto" runs it, with the pinch assist: the gap its meeting point
// leaves between the two tips, and the part of the way the velocity limits leave undone.
constexpr double kPinchWeight = 4.0;
constexpr double kPressWeight = 2.0;
// The free motions' misses: a finger with fewer joints than 3 misses most of them at any
// pose, so they only break ties between poses where the tasks work.
constexpr double kReachWeight = 0.1;
constexpr double kPressMarginM = 0.002;  // push this much past the threshold
constexpr double kPinchMarginM = 0.005;  // close the pinch this much under its threshold
constexpr int kStartSamples = 32;        // sampled starts besides the base and mid-range
constexpr double kMinStepRad = 1e-3;     // the pattern search stops below this step

/// Scores candidate start poses by solving the modelled motions' targets from them. The cost
/// is a sum of per-finger terms (each finger's motions, solved with the finger's IK) plus the
/// assisted pinch's gap, so a trial that changes one variable re-solves only the fingers on
/// it (and the pinch when it is on a pinch finger's chain).
class Evaluator {
 public:
  Evaluator(const urdf::HandModel& model, const AutoHomeInput& input,
            const AutoHomeOptions& options)
      : model_(model), input_(input), options_(options), ik_(model, SolverOptions(input.ik)) {
    const size_t n = model.fingers().size();
    pinch_a_ = model.FingerIndex(input.scene.pinch.finger_a);
    pinch_b_ = model.FingerIndex(input.scene.pinch.finger_b);
    button_ = model.FingerIndex(input.scene.button.finger);
    moves_.resize(n);
    for (size_t i = 0; i < n; ++i) {
      if (!input.observed[i]) continue;
      for (int axis = 0; axis < 3; ++axis) {
        for (double sign : {-1.0, 1.0})
          moves_[i].push_back(Mapped(i, sign * options.reach_m * Eigen::Vector3d::Unit(axis)));
      }
    }
    if (pinch_a_ >= 0 && pinch_b_ >= 0 && input.observed[Index(pinch_a_)] &&
        input.observed[Index(pinch_b_)]) {
      // Each pinch tip moves toward the midpoint until the two are pinch_gap_m apart; the
      // half-way point and the end must both be reachable.
      const Eigen::Vector3d& ha = input.start_tips_h[Index(pinch_a_)];
      const Eigen::Vector3d& hb = input.start_tips_h[Index(pinch_b_)];
      const double apart = (hb - ha).norm();
      const double fraction =
          apart > options.pinch_gap_m ? 0.5 * (apart - options.pinch_gap_m) / apart : 0.0;
      const Eigen::Vector3d closing = fraction * (hb - ha);
      pinch_move_a_ = Mapped(Index(pinch_a_), closing);
      pinch_move_b_ = Mapped(Index(pinch_b_), -closing);
      for (double part : {0.5, 1.0}) {
        pinch_.push_back(moves_[Index(pinch_a_)].size());
        moves_[Index(pinch_a_)].push_back(part * pinch_move_a_);
        moves_[Index(pinch_b_)].push_back(part * pinch_move_b_);
      }
      has_pinch_ = true;
      assist_.emplace(model, pinch_a_, pinch_b_, input.ik, options.pinch_gap_m);
    }
    has_press_ = button_ >= 0 && input.observed[Index(button_)] && !input.scene.button.top_center_m;
    if (has_press_) press_move_ = Mapped(Index(button_), Eigen::Vector3d(0, 0, -options.press_m));
    for (size_t i = 0; i < n; ++i) {
      std::vector<bool> on(model.independent_joints().size(), false);
      for (int v : model.fingers()[i].variables) on[Index(v)] = true;
      on_chain_.push_back(std::move(on));
    }
    current_.assign(n, {});
    trial_ = current_;
  }

  int evaluations() const { return evaluations_; }

  /// Cost of start pose `q` (m), which differs from the accepted pose only in variable
  /// `changed` (-1: anywhere). Accept() makes it the accepted pose.
  double Trial(const Eigen::VectorXd& q, int changed) {
    ++evaluations_;
    const auto on = [&](size_t i) { return changed < 0 || on_chain_[i][Index(changed)]; };
    for (size_t i = 0; i < current_.size(); ++i) trial_[i] = on(i) ? FingerTerm(i, q) : current_[i];
    trial_gap_ = current_gap_;
    if (has_pinch_ && (on(Index(pinch_a_)) || on(Index(pinch_b_)))) trial_gap_ = AssistedGap(q);
    return Total(trial_, trial_gap_, nullptr);
  }
  void Accept() {
    current_ = trial_;
    current_gap_ = trial_gap_;
  }

  /// The accepted pose's cost, its parts written into `detail`.
  void Describe(AutoHomeResult& detail) const { Total(current_, current_gap_, &detail); }

 private:
  struct Term {
    Eigen::Vector3d tip = Eigen::Vector3d::Zero();  ///< tip at the candidate (palm frame, m)
    double reach_m = 0.0;                           ///< summed IK misses of its free motions
    double pinch_m = 0.0;                           ///< summed IK misses along the pinch
    double press_cost_m = 0.0, press_depth_m = 0.0;
  };

  static IkOptions SolverOptions(IkOptions options) {
    options.restarts = 0;  // the search itself explores; one descent per target is enough
    options.seed_samples = 0;
    options.max_iterations = std::min(options.max_iterations, 10);
    return options;
  }

  static size_t Index(int i) { return static_cast<size_t>(i); }

  /// A human displacement mapped into the robot palm frame for finger `finger`.
  Eigen::Vector3d Mapped(size_t finger, const Eigen::Vector3d& delta_h) const {
    return input_.k[finger] * (input_.robot_from_human * delta_h);
  }

  /// The fraction of the joint motion `from` -> `to` the velocity limits allow in motion_s.
  double Fraction(const Eigen::VectorXd& from, const Eigen::VectorXd& to) const {
    const Eigen::VectorXd& v = input_.velocity_limits;
    double needed_s = 0.0;
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (v[i] > 0) needed_s = std::max(needed_s, std::abs(to[i] - from[i]) / v[i]);
    return needed_s > options_.motion_s ? options_.motion_s / needed_s : 1.0;
  }

  /// The gap the pinch assist leaves at the closed pinch from `q`: its meeting point is
  /// sought from the mapped closed-pinch targets' midpoint, as when running (from cold);
  /// the part of the way the velocity limits do not allow in motion_s stays open.
  double AssistedGap(const Eigen::VectorXd& q) {
    const Eigen::VectorXd full = model_.FullPositions(q);
    const Eigen::Vector3d tip_a = model_.TipInPalm(pinch_a_, full);
    const Eigen::Vector3d tip_b = model_.TipInPalm(pinch_b_, full);
    const Eigen::Vector3d a = tip_a + pinch_move_a_, b = tip_b + pinch_move_b_;
    double gap = 0.0;
    assist_->Forget();
    assist_->MeetingPoint(0.5 * (a + b), q, &gap);
    // Both tips move toward the point: after a fraction f they are (1 - f) of their
    // distance apart.
    const double f = Fraction(q, assist_->meeting_joints());
    return gap + (1.0 - f) * (tip_a - tip_b).norm();
  }

  Term FingerTerm(size_t finger, const Eigen::VectorXd& q) {
    Term t;
    const int f = static_cast<int>(finger);
    t.tip = model_.TipInPalm(f, model_.FullPositions(q));
    for (size_t m = 0; m < moves_[finger].size(); ++m) {
      work_ = q;
      const FingerIkResult r = ik_.SolveFinger(f, t.tip + moves_[finger][m], work_);
      const bool pinch = has_pinch_ && (f == pinch_a_ || f == pinch_b_) && m >= pinch_.front();
      (pinch ? t.pinch_m : t.reach_m) += r.error_m;
    }
    if (has_press_ && f == button_) {
      const ButtonOptions& b = input_.scene.button;
      const Eigen::Vector3d axis =
          b.push_axis ? b.push_axis->normalized() : FlexionDirection(model_, f, q);
      work_ = q;
      const Eigen::Vector3d reached = ik_.SolveFinger(f, t.tip + press_move_, work_).tip_in_palm;
      const Eigen::Vector3d moved = Fraction(q, work_) * (reached - t.tip);
      const double along = moved.dot(axis);
      const double lateral = (moved - along * axis).norm();
      t.press_depth_m = std::clamp(along - b.offset_m, 0.0, b.travel_m);
      t.press_cost_m = std::max(0.0, b.offset_m + b.threshold_m + kPressMarginM - along) +
                       std::max(0.0, lateral - 0.5 * b.half_width_m);
    }
    return t;
  }

  double Total(const std::vector<Term>& terms, double assisted_gap, AutoHomeResult* detail) const {
    double reach = 0.0, pinch = 0.0, press = 0.0, depth = 0.0, gap = 0.0;
    for (const Term& t : terms) {
      reach += t.reach_m;
      pinch += t.pinch_m;
      press += t.press_cost_m;
      depth += t.press_depth_m;
    }
    if (has_pinch_) {
      gap =
          (terms[Index(pinch_a_)].tip + pinch_move_a_ - terms[Index(pinch_b_)].tip - pinch_move_b_)
              .norm();
    }
    if (detail) {
      detail->pinch_distance_m = gap;
      detail->assisted_pinch_m = assisted_gap;
      detail->press_depth_m = depth;
      detail->reach_error_m = reach + pinch;
    }
    // The mapped pinch motions count as free motions (the assist closes the pinch). Like the
    // press, the assisted pinch is a task with a threshold: a gap under it (with a margin)
    // costs only as much as a free motion's miss, so a press it would spoil wins.
    const double closed = input_.scene.pinch.threshold_m - kPinchMarginM;
    // The operator starts with the pinch open: so must the robot (else a press closes it).
    double open = 0.0;
    if (has_pinch_)
      open = std::max(0.0, input_.scene.pinch.threshold_m + kPinchMarginM -
                               (terms[Index(pinch_a_)].tip - terms[Index(pinch_b_)].tip).norm());
    return kReachWeight * (reach + pinch + assisted_gap) +
           kPinchWeight * (std::max(0.0, assisted_gap - closed) + open) + kPressWeight * press;
  }

  const urdf::HandModel& model_;
  const AutoHomeInput& input_;
  const AutoHomeOptions& options_;
  HandIk ik_;
  std::optional<PinchAssist> assist_;           ///< with a pinch: the assist robot.home "auto" runs
  double current_gap_ = 0.0, trial_gap_ = 0.0;  ///< assisted pinch gap, accepted and trial (m)
  int pinch_a_ = -1, pinch_b_ = -1, button_ = -1;
  bool has_pinch_ = false, has_press_ = false;
  std::vector<std::vector<Eigen::Vector3d>> moves_;  ///< per finger: mapped motions (m)
  std::vector<size_t> pinch_;  ///< indices of the pinch motions in the pinch fingers' moves_
  Eigen::Vector3d pinch_move_a_ = Eigen::Vector3d::Zero(), pinch_move_b_ = pinch_move_a_;
  Eigen::Vector3d press_move_ = Eigen::Vector3d::Zero();
  std::vector<std::vector<bool>> on_chain_;  ///< per finger, per independent variable
  std::vector<Term> current_, trial_;
  Eigen::VectorXd work_;
  int evaluations_ = 0;
};

void CheckInput(const urdf::HandModel& model, const AutoHomeInput& input,
                const AutoHomeOptions& options) {
  const size_t n = model.fingers().size();
  if (input.start_tips_h.size() != n || input.observed.size() != n || input.k.size() != n)
    throw std::invalid_argument("auto home: start tips, observed flags and k need one per finger");
  if (input.base.size() != static_cast<Eigen::Index>(model.independent_joints().size()))
    throw std::invalid_argument("auto home: base pose has the wrong size");
  if (input.velocity_limits.size() != 0 && input.velocity_limits.size() != input.base.size())
    throw std::invalid_argument("auto home: velocity limits have the wrong size");
  for (size_t i = 0; i < n; ++i) {
    if (!(input.k[i] > 0) || !input.start_tips_h[i].allFinite())
      throw std::invalid_argument("auto home: k must be > 0 and start tips finite");
  }
  if (!(options.pinch_gap_m >= 0) || !(options.press_m > 0) || !(options.reach_m > 0) ||
      !(options.motion_s > 0) || options.max_evaluations < 1)
    throw std::invalid_argument(
        "auto home: pinch_gap_m must be >= 0, press_m, reach_m and motion_s > 0, "
        "max_evaluations >= 1");
}

}  // namespace

AutoHomeResult ChooseAutoHome(const urdf::HandModel& model, const AutoHomeInput& input,
                              const AutoHomeOptions& options) {
  CheckInput(model, input, options);
  Evaluator evaluator(model, input, options);
  // The free variables: on some finger's chain and not locked.
  std::vector<bool> free(model.independent_joints().size(), false);
  for (const auto& f : model.fingers())
    for (int v : f.variables) free[static_cast<size_t>(v)] = true;
  for (int v : input.ik.locked_variables) free.at(static_cast<size_t>(v)) = false;
  std::vector<int> variables;
  Eigen::VectorXd lower = input.base, upper = input.base;
  for (size_t v = 0; v < free.size(); ++v) {
    if (!free[v]) continue;
    variables.push_back(static_cast<int>(v));
    const urdf::IndependentBounds& b = model.independent_bounds()[v];
    const auto i = static_cast<Eigen::Index>(v);
    lower[i] = std::isfinite(b.lower) ? b.lower : input.base[i] - M_PI;
    upper[i] = std::isfinite(b.upper) ? b.upper : input.base[i] + M_PI;
  }
  // Starts: the base pose, mid-range, and seeded samples of the bounds.
  Eigen::VectorXd best = input.base.cwiseMax(lower).cwiseMin(upper);
  double best_cost = evaluator.Trial(best, -1);
  evaluator.Accept();
  std::mt19937 rng(20261218u);
  for (int s = 0; s <= kStartSamples; ++s) {
    Eigen::VectorXd q = best;
    for (int v : variables) {
      const double u = s == 0 ? 0.5 : static_cast<double>(rng()) / 4294967296.0;
      q[v] = lower[v] + u * (upper[v] - lower[v]);
    }
    const double cost = evaluator.Trial(q, -1);
    if (cost < best_cost) {
      best_cost = cost;
      best = q;
      evaluator.Accept();
    }
  }
  // Pattern search: try +-step on each free variable, halve the steps when none helps.
  Eigen::VectorXd step = 0.25 * (upper - lower);
  while (evaluator.evaluations() < options.max_evaluations) {
    bool improved = false;
    for (int v : variables) {
      for (double sign : {1.0, -1.0}) {
        if (evaluator.evaluations() >= options.max_evaluations) break;
        Eigen::VectorXd q = best;
        q[v] = std::clamp(best[v] + sign * step[v], lower[v], upper[v]);
        if (q[v] == best[v]) continue;
        const double cost = evaluator.Trial(q, v);
        if (cost < best_cost - 1e-12) {
          best_cost = cost;
          best = std::move(q);
          evaluator.Accept();
          improved = true;
          break;
        }
      }
    }
    if (improved) continue;
    step *= 0.5;
    double largest = 0.0;
    for (int v : variables) largest = std::max(largest, step[v]);
    if (largest < kMinStepRad) break;
  }
  AutoHomeResult result;
  result.home = best;
  evaluator.Describe(result);
  result.evaluations = evaluator.evaluations();
  return result;
}

}  // namespace teleop::mapping
