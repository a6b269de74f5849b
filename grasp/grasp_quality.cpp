#include "grasp/grasp_quality.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace teleop::grasp {
namespace {

// The origin counts as inside only this far from every facet: a hull that merely touches it
// (a flat or unbalanced grasp, up to rounding) is no force closure.
constexpr double kInsideTolerance = 1e-9;

// Qhull reports why a hull failed (a flat or too small input) on its error stream; those are
// expected per-frame outcomes here, so that stream goes nowhere.
std::FILE* QuietStream() {
  static std::FILE* const stream = std::fopen("/dev/null", "w");
  return stream != nullptr ? stream : stderr;
}

// Any unit vector perpendicular to the unit vector `n`.
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& n) {
  const Eigen::Vector3d helper =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(helper).normalized();
}

}  // namespace

GraspQualityMeasure::GraspQualityMeasure(const QualityOptions& options) : options_(options) {
  if (!(options.torque_scale_m > 0.0) || !std::isfinite(options.torque_scale_m)) {
    throw std::invalid_argument("grasp quality: torque_scale_m must be positive");
  }
  if (options.cone_edges < 3) {
    throw std::invalid_argument("grasp quality: cone_edges must be at least 3");
  }
}

std::vector<Wrench> GraspQualityMeasure::ContactWrenches(
    const std::vector<Contact>& contacts) const {
  std::vector<Wrench> wrenches;
  wrenches.reserve(contacts.size() * options_.cone_edges);
  for (const Contact& contact : contacts) {
    const double length = contact.normal.norm();
    if (!(length > 0.0) || !std::isfinite(length) || !contact.point_m.allFinite()) continue;
    const Eigen::Vector3d push = -contact.normal / length;
    const Eigen::Vector3d lever = (contact.point_m - options_.center_m) / options_.torque_scale_m;
    const double mu = std::isfinite(contact.friction) ? std::max(0.0, contact.friction) : 0.0;
    const int edges = mu > 0.0 ? options_.cone_edges : 1;
    const Eigen::Vector3d t1 = Perpendicular(push);
    const Eigen::Vector3d t2 = push.cross(t1);
    for (int k = 0; k < edges; ++k) {
      const double angle = 2.0 * M_PI * k / edges;
      const Eigen::Vector3d force = push + mu * (std::cos(angle) * t1 + std::sin(angle) * t2);
      Wrench wrench;
      wrench << force, lever.cross(force);
      wrenches.push_back(wrench);
    }
  }
  return wrenches;
}

GraspQuality GraspQualityMeasure::Evaluate(const std::vector<Contact>& contacts) const {
  return WrenchHullQuality(ContactWrenches(contacts));
}

namespace {

// True when the wrenches' affine span is all of 6D (else the hull is flat: no volume, no
// interior, no force closure).
bool FullDimensional(const std::vector<Wrench>& wrenches) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> spread(6, wrenches.size() - 1);
  for (size_t i = 1; i < wrenches.size(); ++i)
    spread.col(static_cast<Eigen::Index>(i - 1)) = wrenches[i] - wrenches[0];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(spread);
  const auto& sigma = svd.singularValues();
  return sigma[5] > 1e-9 * std::max(1.0, sigma[0]);
}

// One Qhull run with `options`; false when Qhull gave up (a precision error).
bool RunQhull(const std::vector<coordT>& points, const char* options, GraspQuality* quality) {
  qhT state;
  qhT* qh = &state;
  std::FILE* quiet = QuietStream();
  qh_zero(qh, quiet);
  char command[32];
  std::snprintf(command, sizeof command, "%s", options);
  const int exit_code =
      qh_new_qhull(qh, 6, static_cast<int>(points.size() / 6), const_cast<coordT*>(points.data()),
                   False, command, nullptr, quiet);
  if (exit_code == 0) {
    double nearest = std::numeric_limits<double>::infinity();
    facetT* facet;
    FORALLfacets {
      // Outward unit normals: inside points satisfy normal . x + offset <= 0, so the origin's
      // distance to the facet's plane is -offset.
      nearest = std::min(nearest, -facet->offset);
    }
    quality->volume = qh->totvol;
    if (nearest > kInsideTolerance && std::isfinite(nearest)) {
      quality->force_closure = true;
      quality->epsilon = nearest;
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int still_long = 0, total_long = 0;
  qh_memfreeshort(qh, &still_long, &total_long);
  return exit_code == 0;
}

}  // namespace

GraspQuality WrenchHullQuality(const std::vector<Wrench>& wrenches) {
  GraspQuality quality;
  quality.wrenches = static_cast<int>(wrenches.size());
  // A 6D hull needs at least 7 points spanning all six dimensions.
  if (wrenches.size() < 7 || !FullDimensional(wrenches)) return quality;
  std::vector<coordT> points;
  points.reserve(wrenches.size() * 6);
  for (const Wrench& w : wrenches) points.insert(points.end(), w.data(), w.data() + 6);
  // Without pre-merging (Q0) a 6D hull of a few friction cones takes about a millisecond;
  // Qhull's default merging takes 10-20 ms on the same (each cone's edges are coplanar). If
  // Q0 meets a precision problem, the joggled hull (QJ) is the fallback.
  if (!RunQhull(points, "qhull Q0 FA", &quality)) {
    quality = GraspQuality{};
    quality.wrenches = static_cast<int>(wrenches.size());
    RunQhull(points, "qhull QJ FA", &quality);
  }
  return quality;
}

}  // namespace teleop::grasp
