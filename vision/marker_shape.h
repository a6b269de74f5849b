#pragma once

#include <vector>

namespace teleop::vision {

/// A regular polygon fitted to a radial profile (see FitRegularPolygon).
struct PolygonFit {
  int edges = 0;               ///< 0 when no edge count in range fits
  double harmonic = 0.0;       ///< amplitude of the edge-count harmonic / mean radius
  double residual = 1.0;       ///< RMS(profile - fitted polygon) / circumradius
  double vertex_angle = 0.0;   ///< angle of one vertex, rad, same origin as the profile
  double circumradius = 0.0;   ///< same unit as the profile
  double max_deviation = 1.0;  ///< max |profile - fitted polygon| / circumradius over the rays
};

/// Fits a regular polygon to `radii[k]`, the distance from the centre to the outline
/// along angle 2*pi*k/K (K = radii.size(), counter-clockwise from +x). The edge count
/// is the dominant harmonic of the profile among [min_edges, max_edges]; the fit then
/// gives the vertex angle, circumradius and residual. Throws std::invalid_argument if
/// K < 4 * max_edges or the range is empty.
PolygonFit FitRegularPolygon(const std::vector<float>& radii, int min_edges, int max_edges);

}  // namespace teleop::vision
