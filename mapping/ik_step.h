#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace teleop::mapping {

/// The damped least squares step of the IK, shared by the per-finger descent (3 x n
/// Jacobian) and the group solve (3m x n): step = J_a^T (J_a J_a^T + lambda^2 I)^-1 e over
/// the active columns J_a. `active[c]` starts true for the free variables; a variable at a
/// bound (`x` against `lower` / `upper`) whose step points outward is made inactive and the
/// step solved again, until none is. Returns false when no variable can move or the step is
/// not finite. Angles in rad (or m), residual `error` in m.
template <typename Jacobian, typename Vector, typename Residual, typename Flags>
bool ActiveSetDlsStep(const Jacobian& jacobian, const Vector& x, const Vector& lower,
                      const Vector& upper, const Residual& error, double damping2, Flags& active,
                      Vector& step) {
  const Eigen::Index n = jacobian.cols();
  if (n == 0) return false;
  Jacobian masked = jacobian;
  for (Eigen::Index c = 0; c < n; ++c) {
    if (!active[c]) masked.col(c).setZero();
  }
  bool any = false;
  for (Eigen::Index pass = 0; pass <= n; ++pass) {
    auto normal = (masked * masked.transpose()).eval();
    normal.diagonal().array() += damping2;
    step = masked.transpose() * normal.llt().solve(error);
    bool dropped = false;
    any = false;
    for (Eigen::Index c = 0; c < n; ++c) {
      if (!active[c]) continue;
      if ((x[c] <= lower[c] && step[c] < 0.0) || (x[c] >= upper[c] && step[c] > 0.0)) {
        active[c] = false;
        masked.col(c).setZero();
        dropped = true;
      } else {
        any = true;
      }
    }
    if (!dropped) break;
  }
  return any && step.allFinite() && step.cwiseAbs().maxCoeff() > 0.0;
}

}  // namespace teleop::mapping
