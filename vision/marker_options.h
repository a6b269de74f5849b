#pragma once

namespace teleop::vision {

/// Tuning of MarkerDetector (the paper's position + shape identification). Sizes are
/// the polygon's diameter across its vertices, in pixels of the full-resolution image.
struct MarkerDetectorOptions {
  /// Smallest polygon detected, px across its vertices (~12 px is the design minimum).
  double min_marker_px = 10.0;
  /// Largest polygon detected, px across its vertices.
  double max_marker_px = 120.0;
  /// Smallest and largest edge count reported.
  int min_edges = 3, max_edges = 8;
  /// Minimum white-minus-black difference (grey levels, 0..255) of a marker and its patch.
  double min_contrast = 50.0;
  /// Minimum (white - black) / (white + black) of a marker and its patch: a dark blob on
  /// a mid-grey background is not "surrounded by white" (and the ratio survives dimming).
  double min_relative_contrast = 0.6;
  /// White ring test: along every ray, some pixel between the polygon edge and
  /// max(edge * white_ring_ratio, edge + white_ring_min_px) must be white.
  double white_ring_ratio = 1.3;
  /// See white_ring_ratio, px.
  double white_ring_min_px = 2.5;
  /// A ray's pixel is "white" when above black + white_fraction * (white - black).
  double white_fraction = 0.7;
  /// Fraction of the rays that must find white around the polygon.
  double min_ring_rays_fraction = 0.95;
  /// Position test, "surrounded by a larger white area": along each ray the white patch
  /// must end (a sample below white - patch_drop * (white - black)) within
  /// max_patch_ratio polygon circumradii of the centre, so the patch is brighter than
  /// what surrounds it. A dark polygon on a grey background has no patch and is refused.
  double patch_drop = 0.2;
  /// See patch_drop: the largest patch radius / polygon circumradius looked for.
  double max_patch_ratio = 2.5;
  /// Occlusion test: at most 1 - min_patch_rays_fraction of the rays may meet the patch
  /// border early (closer than 1 - max_patch_spread times the median border distance):
  /// the patch whole, all the way round. Half the rays must find the border at all.
  double min_patch_rays_fraction = 0.9;
  /// See min_patch_rays_fraction.
  double max_patch_spread = 0.2;
  /// Occlusion test: one ray of the outline may be off the fitted regular polygon by at
  /// most max(max_outline_deviation * circumradius, max_outline_deviation_px) (a cut
  /// corner or a bitten edge; blur rounds a small polygon's corners by about a pixel).
  double max_outline_deviation = 0.12;
  /// See max_outline_deviation, px.
  double max_outline_deviation_px = 1.5;
  /// Rays cast from the centroid to find the sub-pixel outline (power of two, 32..256).
  int ray_count = 64;
  /// Shape test: the edge-count harmonic of the outline's radial profile, relative to
  /// its mean radius, must be at least this.
  double min_harmonic = 0.004;
  /// Shape test: RMS deviation of the radial profile from the fitted regular polygon
  /// (relative to its radius) must be at most this.
  double max_shape_residual = 0.075;
  /// The weighted centroid uses the dark region dilated by this many pixels (1 or 2).
  int centroid_dilate_px = 2;
  /// Coarse search decimation (power of two: 2 or 4). 4 is fast and finds polygons
  /// down to ~10 px across.
  int coarse_factor = 4;
};

}  // namespace teleop::vision
