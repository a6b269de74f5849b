#include "mapping/ik_group.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mapping/ik_step.h"

namespace teleop::mapping {

namespace {
constexpr int kMaxHalvings = 6;
}  // namespace

FingerGroupIk::FingerGroupIk(const std::vector<FingerChain>& chains, std::vector<int> members,
                             std::vector<int> free_variables)
    : members_(std::move(members)) {
  // Only the free variables some member actually has.
  for (int v : free_variables) {
    for (int f : members_) {
      const std::vector<int>& vars = chains[static_cast<size_t>(f)].variables();
      if (std::binary_search(vars.begin(), vars.end(), v)) {
        variables_.push_back(v);
        break;
      }
    }
  }
  const auto n = static_cast<Eigen::Index>(variables_.size());
  lower_.resize(n);
  upper_.resize(n);
  for (int f : members_) {
    const FingerChain& chain = chains[static_cast<size_t>(f)];
    std::vector<int>& columns = column_.emplace_back(static_cast<size_t>(chain.size()), -1);
    for (int k = 0; k < chain.size(); ++k) {
      const auto it = std::lower_bound(variables_.begin(), variables_.end(), chain.variables()[k]);
      if (it == variables_.end() || *it != chain.variables()[k]) continue;
      const auto c = static_cast<int>(it - variables_.begin());
      columns[static_cast<size_t>(k)] = c;
      lower_[c] = chain.lower()[k];
      upper_[c] = chain.upper()[k];
    }
  }
}

double FingerGroupIk::Evaluate(const std::vector<FingerChain>& chains, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& independent, Eigen::MatrixXd* jacobian,
                               Eigen::VectorXd& residual,
                               std::vector<Eigen::Vector3d>& tips) const {
  if (jacobian != nullptr)
    jacobian->setZero(3 * static_cast<Eigen::Index>(members_.size()), x.size());
  residual.resize(3 * static_cast<Eigen::Index>(members_.size()));
  tips.resize(members_.size());
  FingerJacobian local;
  for (size_t m = 0; m < members_.size(); ++m) {
    const FingerChain& chain = chains[static_cast<size_t>(members_[m])];
    FingerVector q(chain.size());
    for (int k = 0; k < chain.size(); ++k) {
      const int c = column_[m][static_cast<size_t>(k)];
      q[k] = c >= 0 ? x[c] : independent[chain.variables()[k]];
    }
    tips[m] = chain.Tip(q, jacobian != nullptr ? &local : nullptr);
    const auto row = 3 * static_cast<Eigen::Index>(m);
    residual.segment<3>(row) = targets_[m] - tips[m];
    if (jacobian == nullptr) continue;
    for (int k = 0; k < chain.size(); ++k) {
      const int c = column_[m][static_cast<size_t>(k)];
      if (c >= 0) jacobian->block<3, 1>(row, c) += local.col(k);
    }
  }
  return residual.norm();
}

void FingerGroupIk::Solve(const std::vector<FingerChain>& chains,
                          const std::vector<Eigen::Vector3d>& targets_in_palm,
                          const IkOptions& options, Eigen::VectorXd& independent,
                          std::vector<FingerIkResult>& results) {
  const auto n = static_cast<Eigen::Index>(variables_.size());
  Eigen::VectorXd x(n);
  for (Eigen::Index c = 0; c < n; ++c) {
    const double value = independent[variables_[static_cast<size_t>(c)]];
    x[c] = std::isfinite(value) ? std::clamp(value, lower_[c], upper_[c])
                                : std::clamp(0.0, lower_[c], upper_[c]);
  }
  // A non-finite target holds its finger's current tip.
  std::vector<Eigen::Vector3d> tips;
  Eigen::VectorXd residual;
  targets_.assign(members_.size(), Eigen::Vector3d::Zero());
  Evaluate(chains, x, independent, nullptr, residual, tips);
  std::vector<bool> finite(members_.size());
  for (size_t m = 0; m < members_.size(); ++m) {
    const Eigen::Vector3d& target = targets_in_palm[static_cast<size_t>(members_[m])];
    finite[m] = target.allFinite();
    targets_[m] = finite[m] ? target : tips[m];
  }
  Eigen::MatrixXd jacobian;
  double error = Evaluate(chains, x, independent, &jacobian, residual, tips);
  const auto all_within = [&](const Eigen::VectorXd& r) {
    for (Eigen::Index row = 0; row < r.size(); row += 3) {
      if (r.segment<3>(row).norm() > options.tolerance_m) return false;
    }
    return true;
  };
  int iterations = 0;
  const double damping2 = options.damping * options.damping;
  while (iterations < options.max_iterations && !all_within(residual)) {
    ++iterations;
    const double lambda2 = damping2 + std::pow(options.residual_damping * error, 2);
    Eigen::VectorXd step;
    std::vector<char> active(static_cast<size_t>(n), 1);
    if (!ActiveSetDlsStep(jacobian, x, lower_, upper_, residual, lambda2, active, step)) break;
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > options.max_step_rad) step *= options.max_step_rad / largest;
    double improvement = -1.0;
    Eigen::VectorXd trial_residual;
    std::vector<Eigen::Vector3d> trial_tips;
    Eigen::MatrixXd trial_jacobian;
    for (int halving = 0; halving <= kMaxHalvings && improvement < 0.0; ++halving) {
      const Eigen::VectorXd trial = (x + step).cwiseMax(lower_).cwiseMin(upper_);
      const double trial_error =
          Evaluate(chains, trial, independent, &trial_jacobian, trial_residual, trial_tips);
      if (trial_error < error) {
        improvement = error - trial_error;
        x = trial;
        jacobian = trial_jacobian;
        residual = trial_residual;
        tips = trial_tips;
        error = trial_error;
      }
      step *= 0.5;
    }
    if (improvement < options.stall_m) break;
  }
  for (Eigen::Index c = 0; c < n; ++c) independent[variables_[static_cast<size_t>(c)]] = x[c];
  for (size_t m = 0; m < members_.size(); ++m) {
    FingerIkResult& r = results[static_cast<size_t>(members_[m])];
    r.tip_in_palm = tips[m];
    r.iterations = iterations;
    r.error_m = finite[m] ? residual.segment<3>(3 * static_cast<Eigen::Index>(m)).norm()
                          : std::numeric_limits<double>::infinity();
    r.status = r.error_m <= options.tolerance_m ? IkStatus::kConverged : IkStatus::kClamped;
  }
}

}  // namespace teleop::mapping
