#include "mapping/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "mapping/ik_step.h"

namespace teleop::mapping {

namespace {

constexpr int kMaxHalvings = 6;
constexpr int kMaxRestarts = kMaxIkRestarts;
constexpr size_t kMaxGroupSeeded = 8;  // group members whose own joints restarts reseed
constexpr int kPrimes[kMaxFingerVariables] = {2, 3, 5, 7, 11, 13, 17, 19};

/// Radical inverse of `index` in `base`: the Halton sequence coordinate in (0, 1).
double Halton(int index, int base) {
  double result = 0.0;
  double fraction = 1.0;
  while (index > 0) {
    fraction /= base;
    result += fraction * (index % base);
    index /= base;
  }
  return result;
}

/// A finite interval to spread seeds in: the limits, or 2*pi wide where a limit is infinite.
void SeedRange(double lower, double upper, double& from, double& to) {
  constexpr double kTurn = 2.0 * std::numbers::pi;
  from = std::isfinite(lower) ? lower : (std::isfinite(upper) ? upper - kTurn : -0.5 * kTurn);
  to = std::isfinite(upper) ? upper : from + kTurn;
}

double Home(double lower, double upper) { return std::clamp(0.0, lower, upper); }

bool IsFree(unsigned mask, int k) { return (mask >> k) & 1u; }

}  // namespace

HandIk::HandIk(const urdf::HandModel& model, IkOptions options) : model_(model), options_(options) {
  if (options_.max_iterations < 1) throw std::invalid_argument("IK: max_iterations must be >= 1");
  if (!(options_.tolerance_m > 0.0)) throw std::invalid_argument("IK: tolerance_m must be > 0");
  if (!(options_.damping > 0.0)) throw std::invalid_argument("IK: damping must be > 0");
  if (!(options_.max_step_rad > 0.0)) throw std::invalid_argument("IK: max_step_rad must be > 0");
  if (!(options_.stall_m >= 0.0)) throw std::invalid_argument("IK: stall_m must be >= 0");
  if (!(options_.residual_damping >= 0.0)) {
    throw std::invalid_argument("IK: residual_damping must be >= 0");
  }
  if (options_.restarts < 0 || options_.restarts > kMaxRestarts) {
    throw std::invalid_argument("IK: restarts must be in [0, " + std::to_string(kMaxRestarts) +
                                "]");
  }
  if (options_.seed_samples < 0) throw std::invalid_argument("IK: seed_samples must be >= 0");
  if (!(options_.restart_skip_m >= 0.0)) {
    throw std::invalid_argument("IK: restart_skip_m must be >= 0");
  }
  const size_t variables = model_.independent_joints().size();
  std::vector<bool> locked(variables, false);
  for (int v : options_.locked_variables) {
    if (v < 0 || static_cast<size_t>(v) >= variables) {
      throw std::invalid_argument("IK: locked variable " + std::to_string(v) +
                                  " out of range [0, " + std::to_string(variables) + ")");
    }
    locked[static_cast<size_t>(v)] = true;
  }
  for (int f = 0; f < static_cast<int>(model_.fingers().size()); ++f) {
    const FingerChain& chain = chains_.emplace_back(model_, f);
    unsigned mask = 0;
    for (int k = 0; k < chain.size(); ++k) {
      if (!locked[static_cast<size_t>(chain.variables()[k])]) mask |= 1u << k;
    }
    owned_mask_.push_back(mask);
    memory_.emplace_back();
    std::vector<FingerVector>& samples = sample_q_.emplace_back();
    std::vector<Eigen::Vector3d>& tips = sample_tip_.emplace_back();
    for (int s = 0; s < options_.seed_samples; ++s) {
      FingerVector sample(chain.size());
      for (int k = 0; k < chain.size(); ++k) {
        double from = 0.0;
        double to = 0.0;
        SeedRange(chain.lower()[k], chain.upper()[k], from, to);
        const double u = s == 0 ? 0.5 : Halton(s, kPrimes[k]);
        sample[k] = std::clamp(from + u * (to - from), chain.lower()[k], chain.upper()[k]);
      }
      samples.push_back(sample);
      tips.push_back(chain.Tip(sample, nullptr));
    }
  }
  GroupSharedFingers(locked);
}

void HandIk::GroupSharedFingers(const std::vector<bool>& locked) {
  // Union-find over fingers: two fingers join when a free variable is on both chains.
  const int fingers = static_cast<int>(chains_.size());
  std::vector<int> parent(static_cast<size_t>(fingers));
  for (int f = 0; f < fingers; ++f) parent[static_cast<size_t>(f)] = f;
  const auto root = [&](int f) {
    while (parent[static_cast<size_t>(f)] != f) f = parent[static_cast<size_t>(f)];
    return f;
  };
  std::vector<int> first_finger(locked.size(), -1);
  for (int f = 0; f < fingers; ++f) {
    for (int v : chains_[static_cast<size_t>(f)].variables()) {
      if (locked[static_cast<size_t>(v)]) continue;
      int& first = first_finger[static_cast<size_t>(v)];
      if (first < 0) {
        first = f;
      } else {
        parent[static_cast<size_t>(root(f))] = root(first);
      }
    }
  }
  std::vector<int> fingers_on(locked.size(), 0);
  for (const FingerChain& chain : chains_) {
    for (int v : chain.variables()) ++fingers_on[static_cast<size_t>(v)];
  }
  for (int f = 0; f < fingers; ++f) {
    const FingerChain& chain = chains_[static_cast<size_t>(f)];
    unsigned mask = 0;
    for (int k = 0; k < chain.size(); ++k) {
      const auto v = static_cast<size_t>(chain.variables()[k]);
      if (!locked[v] && fingers_on[v] == 1) mask |= 1u << k;
    }
    alone_mask_.push_back(mask);
  }
  std::vector<int> free_variables;
  for (size_t v = 0; v < locked.size(); ++v) {
    if (!locked[v]) free_variables.push_back(static_cast<int>(v));
  }
  group_of_.assign(static_cast<size_t>(fingers), -1);
  for (int f = 0; f < fingers; ++f) {
    std::vector<int> members;
    for (int g = 0; g < fingers; ++g) {
      if (root(g) == root(f)) members.push_back(g);
    }
    if (members.size() < 2 || members.front() != f) continue;
    for (int g : members) group_of_[static_cast<size_t>(g)] = static_cast<int>(groups_.size());
    groups_.emplace_back(chains_, members, free_variables);
    group_memory_.emplace_back();
  }
  for (int f = 0; f < fingers; ++f) {
    const int g = root(f);
    if (group_of_[static_cast<size_t>(f)] < 0 && g != f) {
      group_of_[static_cast<size_t>(f)] = group_of_[static_cast<size_t>(g)];
    }
  }
}

void HandIk::CheckSize(const Eigen::VectorXd& independent) const {
  const auto expected = static_cast<Eigen::Index>(model_.independent_joints().size());
  if (independent.size() != expected) {
    throw std::invalid_argument("IK: independent vector has " + std::to_string(independent.size()) +
                                " entries, the model has " + std::to_string(expected));
  }
}

FingerIkResult HandIk::SolveFinger(int finger, const Eigen::Vector3d& target_in_palm,
                                   Eigen::VectorXd& independent) {
  if (finger < 0 || finger >= static_cast<int>(chains_.size())) {
    throw std::invalid_argument("IK: finger index " + std::to_string(finger) +
                                " out of range [0, " + std::to_string(chains_.size()) + ")");
  }
  CheckSize(independent);
  return Solve(finger, target_in_palm, owned_mask_[static_cast<size_t>(finger)], independent);
}

std::vector<FingerIkResult> HandIk::SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm,
                                              Eigen::VectorXd& independent) {
  std::vector<FingerIkResult> results;
  SolveHand(targets_in_palm, independent, results);
  return results;
}

void HandIk::SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm,
                       Eigen::VectorXd& independent, std::vector<FingerIkResult>& results) {
  if (targets_in_palm.size() != chains_.size()) {
    throw std::invalid_argument("IK: " + std::to_string(targets_in_palm.size()) +
                                " targets for a hand of " + std::to_string(chains_.size()) +
                                " fingers");
  }
  CheckSize(independent);
  results.resize(chains_.size());
  for (size_t f = 0; f < chains_.size(); ++f) {
    const int group = group_of_[f];
    if (group < 0) {
      results[f] = Solve(static_cast<int>(f), targets_in_palm[f], owned_mask_[f], independent);
    } else if (groups_[static_cast<size_t>(group)].members().front() == static_cast<int>(f)) {
      SolveGroup(static_cast<size_t>(group), targets_in_palm, independent, results);
    }
  }
}

void HandIk::SolveGroup(size_t group, const std::vector<Eigen::Vector3d>& targets,
                        Eigen::VectorXd& independent, std::vector<FingerIkResult>& results) {
  FingerGroupIk& solver = groups_[group];
  GroupMemory& memory = group_memory_[group];
  const std::vector<int>& members = solver.members();
  // Summed error of the members (+inf targets count as 0: they hold) and whether all met.
  const auto score = [&](const std::vector<FingerIkResult>& r, bool& converged) {
    double sum = 0.0;
    converged = true;
    for (int m : members) {
      const FingerIkResult& one = r[static_cast<size_t>(m)];
      if (std::isfinite(one.error_m)) sum += one.error_m;
      converged = converged && one.status == IkStatus::kConverged;
    }
    return sum;
  };
  group_start_ = independent;
  solver.Solve(chains_, targets, options_, independent, results);
  bool converged = false;
  double best = score(results, converged);
  bool still_out = memory.clamped && memory.output.size() == independent.size() &&
                   memory.output == group_start_ && memory.restart_targets.size() == members.size();
  for (size_t i = 0; still_out && i < members.size(); ++i) {
    still_out = (targets[static_cast<size_t>(members[i])] - memory.restart_targets[i]).norm() <
                options_.restart_skip_m;
  }
  if (!converged && !still_out && options_.restarts > 0) {
    memory.restart_targets.clear();
    for (int m : members) memory.restart_targets.push_back(targets[static_cast<size_t>(m)]);
    std::array<std::array<int, kMaxIkRestarts>, kMaxGroupSeeded> nearest{};
    std::vector<int> count;
    for (size_t i = 0; i < members.size() && i < nearest.size(); ++i) {
      const int m = members[i];
      count.push_back(targets[static_cast<size_t>(m)].allFinite()
                          ? NearestSamples(m, targets[static_cast<size_t>(m)], nearest[i])
                          : 0);
    }
    group_results_.resize(results.size());
    int iterations = results[static_cast<size_t>(members.front())].iterations;
    for (int r = 0; r < options_.restarts && !converged; ++r) {
      group_trial_ = group_start_;
      for (size_t i = 0; i < count.size(); ++i) {
        const auto m = static_cast<size_t>(members[i]);
        const FingerChain& chain = chains_[m];
        const auto mid = [&](int k) { return Home(chain.lower()[k], chain.upper()[k]); };
        for (int k = 0; k < chain.size(); ++k) {
          const int v = chain.variables()[k];
          if (IsFree(alone_mask_[m], k) && r < count[i]) {
            group_trial_[v] =
                sample_q_[m][static_cast<size_t>(nearest[i][static_cast<size_t>(r)])][k];
          } else if (IsFree(owned_mask_[m], k) && !IsFree(alone_mask_[m], k) && r % 2 == 1) {
            group_trial_[v] = mid(k);  // a shared joint (a wrist) back to its home
          }
        }
      }
      solver.Solve(chains_, targets, options_, group_trial_, group_results_);
      iterations += group_results_[static_cast<size_t>(members.front())].iterations;
      bool trial_converged = false;
      const double trial = score(group_results_, trial_converged);
      if (trial_converged || trial < best - options_.tolerance_m) {
        best = trial;
        converged = trial_converged;
        independent = group_trial_;
        for (int m : members)
          results[static_cast<size_t>(m)] = group_results_[static_cast<size_t>(m)];
      }
    }
    for (int m : members) results[static_cast<size_t>(m)].iterations = iterations;
  }
  memory.clamped = !converged;
  memory.output = independent;
}

int HandIk::Descend(const FingerChain& chain, const Eigen::Vector3d& target, unsigned free_mask,
                    FingerVector& q, Eigen::Vector3d& tip, double& error) const {
  const double damping2 = options_.damping * options_.damping;
  FingerJacobian jacobian;
  tip = chain.Tip(q, &jacobian);
  Eigen::Vector3d residual = target - tip;
  error = residual.norm();
  int iterations = 0;
  while (iterations < options_.max_iterations && error > options_.tolerance_m) {
    ++iterations;
    FingerVector step;
    // Residual-proportional damping (Levenberg-Marquardt style): far from a reachable
    // target the Gauss-Newton step is poor and this turns it toward the gradient.
    const double residual_damping = options_.residual_damping * error;
    std::array<bool, kMaxFingerVariables> active{};
    for (int k = 0; k < chain.size(); ++k) active[static_cast<size_t>(k)] = IsFree(free_mask, k);
    if (!ActiveSetDlsStep(jacobian, q, chain.lower(), chain.upper(), residual,
                          damping2 + residual_damping * residual_damping, active, step)) {
      break;
    }
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > options_.max_step_rad) step *= options_.max_step_rad / largest;
    double improvement = -1.0;
    for (int halving = 0; halving <= kMaxHalvings && improvement < 0.0; ++halving) {
      const FingerVector trial = (q + step).cwiseMax(chain.lower()).cwiseMin(chain.upper());
      FingerJacobian trial_jacobian;
      const Eigen::Vector3d trial_tip = chain.Tip(trial, &trial_jacobian);
      const Eigen::Vector3d trial_residual = target - trial_tip;
      const double trial_error = trial_residual.norm();
      if (trial_error < error) {
        improvement = error - trial_error;
        q = trial;
        jacobian = trial_jacobian;
        tip = trial_tip;
        residual = trial_residual;
        error = trial_error;
      }
      step *= 0.5;
    }
    if (improvement < options_.stall_m) break;
  }
  return iterations;
}

int HandIk::NearestSamples(int finger, const Eigen::Vector3d& target,
                           std::array<int, kMaxIkRestarts>& nearest) const {
  // The `restarts` samples whose tips are nearest the target, kept sorted by distance.
  const int wanted = options_.restarts;
  std::array<double, kMaxRestarts> distance{};
  int count = 0;
  const std::vector<Eigen::Vector3d>& tips = sample_tip_[static_cast<size_t>(finger)];
  for (int s = 0; s < static_cast<int>(tips.size()); ++s) {
    const double d = (tips[static_cast<size_t>(s)] - target).squaredNorm();
    if (count == wanted && d >= distance[static_cast<size_t>(count - 1)]) continue;
    int slot = count < wanted ? count++ : count - 1;
    for (; slot > 0 && distance[static_cast<size_t>(slot - 1)] > d; --slot) {
      distance[static_cast<size_t>(slot)] = distance[static_cast<size_t>(slot - 1)];
      nearest[static_cast<size_t>(slot)] = nearest[static_cast<size_t>(slot - 1)];
    }
    distance[static_cast<size_t>(slot)] = d;
    nearest[static_cast<size_t>(slot)] = s;
  }
  return count;
}

void HandIk::Restart(int finger, const Eigen::Vector3d& target, unsigned free_mask,
                     const FingerVector& start, FingerVector& best, double& best_error,
                     FingerIkResult& result) const {
  if (options_.restarts == 0) return;
  std::array<int, kMaxRestarts> nearest{};
  const int count = NearestSamples(finger, target, nearest);
  const FingerChain& chain = chains_[static_cast<size_t>(finger)];
  for (int r = 0; r < count && best_error > options_.tolerance_m; ++r) {
    const FingerVector& seed = sample_q_[static_cast<size_t>(finger)]
                                        [static_cast<size_t>(nearest[static_cast<size_t>(r)])];
    FingerVector q = start;
    for (int k = 0; k < chain.size(); ++k) {
      if (IsFree(free_mask, k)) q[k] = seed[k];
    }
    Eigen::Vector3d tip;
    double error = 0.0;
    result.iterations += Descend(chain, target, free_mask, q, tip, error);
    if (error < best_error - options_.tolerance_m || error <= options_.tolerance_m) {
      best = q;
      best_error = error;
      result.tip_in_palm = tip;
    }
  }
}

FingerIkResult HandIk::Solve(int finger, const Eigen::Vector3d& target, unsigned free_mask,
                             Eigen::VectorXd& independent) {
  const FingerChain& chain = chains_[static_cast<size_t>(finger)];
  const int n = chain.size();
  FingerVector start(n);
  for (int k = 0; k < n; ++k) {
    const double lower = chain.lower()[k];
    const double upper = chain.upper()[k];
    const double value = independent[chain.variables()[k]];
    start[k] = std::isfinite(value) ? std::clamp(value, lower, upper) : Home(lower, upper);
  }
  FingerIkResult result;
  FingerVector best = start;
  if (!target.allFinite()) {
    result.status = IkStatus::kClamped;
    result.tip_in_palm = chain.Tip(best, nullptr);
    result.error_m = std::numeric_limits<double>::infinity();
  } else {
    double best_error = 0.0;
    result.iterations = Descend(chain, target, free_mask, best, result.tip_in_palm, best_error);
    ClampMemory& memory = memory_[static_cast<size_t>(finger)];
    const bool still_out = memory.clamped && memory.output == start &&
                           (target - memory.restart_target).norm() < options_.restart_skip_m;
    if (best_error > options_.tolerance_m && !still_out) {
      Restart(finger, target, free_mask, start, best, best_error, result);
      memory.restart_target = target;
    }
    memory.clamped = best_error > options_.tolerance_m;
    memory.output = best;
    result.error_m = best_error;
    result.status = best_error <= options_.tolerance_m ? IkStatus::kConverged : IkStatus::kClamped;
  }
  for (int k = 0; k < n; ++k) {
    if (IsFree(free_mask, k)) independent[chain.variables()[k]] = best[k];
  }
  return result;
}

}  // namespace teleop::mapping
