#include "vision/marker_shape.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

namespace teleop::vision {
namespace {

using Complex = std::complex<double>;

// exp(-i 2 pi k / count) for k in [0, count), by a rotation recurrence.
std::vector<Complex> UnitRoots(int count) {
  std::vector<Complex> roots(count);
  const Complex step = std::polar(1.0, -2.0 * std::numbers::pi / count);
  Complex value = 1.0;
  for (int k = 0; k < count; ++k) {
    if (k % 16 == 0) value = std::polar(1.0, -2.0 * std::numbers::pi * k / count);
    roots[k] = value;
    value *= step;
  }
  return roots;
}

// Radii of a regular n-gon of unit circumradius with a vertex at `vertex_angle`,
// sampled at 2 pi k / count; roots[k] = exp(-i 2 pi k / count).
void PolygonProfile(int edges, double vertex_angle, const std::vector<Complex>& roots,
                    std::vector<double>& out) {
  const int count = static_cast<int>(roots.size());
  const double sector = 2.0 * std::numbers::pi / edges;
  const double apothem = std::cos(std::numbers::pi / edges);
  // Face m (between vertices m and m+1) has its normal at vertex + (m + 1/2) sector;
  // the radius along theta is apothem / cos(theta - normal). m runs over -2..edges+1.
  std::vector<Complex> faces(edges + 4);
  for (int m = -2; m <= edges + 1; ++m) {
    faces[m + 2] = std::polar(1.0, -(vertex_angle + (m + 0.5) * sector));
  }
  out.resize(count);
  for (int k = 0; k < count; ++k) {
    const double theta = 2.0 * std::numbers::pi * k / count;
    int m = static_cast<int>(std::floor((theta - vertex_angle) / sector));
    m = std::clamp(m, -2, edges + 1);
    out[k] = apothem / (std::conj(roots[k]) * faces[m + 2]).real();
  }
}

}  // namespace

PolygonFit FitRegularPolygon(const std::vector<float>& radii, int min_edges, int max_edges) {
  const int count = static_cast<int>(radii.size());
  if (min_edges < 3 || max_edges < min_edges || count < 4 * max_edges) {
    throw std::invalid_argument("FitRegularPolygon: need 3 <= min_edges <= max_edges and " +
                                std::to_string(4 * max_edges) + "+ radii");
  }
  double mean = 0.0;
  for (float r : radii) mean += r;
  mean /= count;
  PolygonFit fit;
  if (!(mean > 0.0)) return fit;

  const std::vector<Complex> roots = UnitRoots(count);
  Complex best_h;
  for (int n = min_edges; n <= max_edges; ++n) {
    Complex h;
    for (int k = 0; k < count; ++k) h += static_cast<double>(radii[k]) * roots[(n * k) % count];
    const double amplitude = 2.0 * std::abs(h) / count / mean;
    if (amplitude > fit.harmonic) {
      fit.harmonic = amplitude;
      fit.edges = n;
      best_h = h;
    }
  }
  if (fit.edges == 0) return fit;

  // r ~ mean + A cos(n theta - alpha), H = (K/2) A exp(-i alpha): a vertex at alpha / n.
  const int n = fit.edges;
  fit.vertex_angle = -std::arg(best_h) / n;
  std::vector<double> ideal;
  PolygonProfile(n, fit.vertex_angle, roots, ideal);
  double sum_rg = 0.0, sum_gg = 0.0;
  for (int k = 0; k < count; ++k) {
    sum_rg += radii[k] * ideal[k];
    sum_gg += ideal[k] * ideal[k];
  }
  fit.circumradius = sum_rg / sum_gg;
  double sum_sq = 0.0, max_abs = 0.0;
  for (int k = 0; k < count; ++k) {
    const double d = radii[k] - fit.circumradius * ideal[k];
    sum_sq += d * d;
    max_abs = std::max(max_abs, std::abs(d));
  }
  fit.max_deviation = max_abs / fit.circumradius;
  fit.residual = std::sqrt(sum_sq / count) / fit.circumradius;
  return fit;
}

}  // namespace teleop::vision
