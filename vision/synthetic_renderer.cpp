#include "vision/synthetic_renderer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "vision/synthetic_board.h"

namespace teleop::vision {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kNoiseRows = 256;
constexpr double kWallDepthM = 1.6;
constexpr double kSkinGrey = 168.0, kWallGrey = 145.0, kSleeveGrey = 18.0;
constexpr double kPatchGrey = 238.0, kInkGrey = 22.0, kFingerWidthM = 0.016;

std::vector<cv::Point3d> WallRectangle(double x0, double y0, double x1, double y1) {
  return {
      {x0, y0, kWallDepthM}, {x1, y0, kWallDepthM}, {x1, y1, kWallDepthM}, {x0, y1, kWallDepthM}};
}

std::vector<cv::Point3d> WallDisc(double x, double y, double r) {
  std::vector<cv::Point3d> out;
  for (int k = 0; k < 48; ++k) {
    const double a = 2 * kPi * k / 48;
    out.emplace_back(x + r * std::cos(a), y + 0.7 * r * std::sin(a), kWallDepthM);
  }
  return out;
}

/// A palm-frame rectangle (z = 0), densely sampled, in the camera frame.
std::vector<cv::Point3d> PalmRectangle(double x0, double y0, double x1, double y1) {
  const Eigen::Isometry3d camera_from_palm = SyntheticPalmFromCamera().inverse();
  const double xs[4] = {x0, x1, x1, x0}, ys[4] = {y0, y0, y1, y1};
  std::vector<cv::Point3d> out;
  for (int e = 0; e < 4; ++e) {
    for (int k = 0; k < 8; ++k) {
      const double u = k / 8.0;
      const Eigen::Vector3d p =
          camera_from_palm * Eigen::Vector3d(xs[e] + u * (xs[(e + 1) % 4] - xs[e]),
                                             ys[e] + u * (ys[(e + 1) % 4] - ys[e]), 0.0);
      out.emplace_back(p.x(), p.y(), p.z());
    }
  }
  return out;
}

/// Knuckle of each finger (palm frame, m), where the drawn finger starts.
const std::map<std::string, Eigen::Vector3d>& Knuckles() {
  static const std::map<std::string, Eigen::Vector3d> knuckles = {
      {"thumb", {-0.010, 0.040, -0.008}},
      {"index", {0.045, 0.028, 0.0}},
      {"middle", {0.045, 0.0, 0.0}},
      {"ring", {0.045, -0.028, 0.0}},
  };
  return knuckles;
}

void FillProjected(cv::Mat& image, const SyntheticView& view, const std::vector<cv::Point3d>& shape,
                   double value) {
  std::vector<cv::Point> pts;
  for (const cv::Point2d& p : ProjectThrough(view, shape)) {
    pts.emplace_back(static_cast<int>(std::lround(p.x * 16)),
                     static_cast<int>(std::lround(p.y * 16)));
  }
  cv::fillPoly(image, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(value), cv::LINE_AA, 4);
}

}  // namespace

SyntheticRenderer::SyntheticRenderer(const StereoCalibration& calibration,
                                     const SyntheticRenderOptions& options)
    : options_(options) {
  const cv::Size size = calibration.image_size;
  views_[0] = {calibration.M1.clone(), calibration.D1.clone(), cv::Mat::zeros(3, 1, CV_64F),
               cv::Mat::zeros(3, 1, CV_64F), size};
  cv::Mat rvec;
  cv::Rodrigues(calibration.R, rvec);
  views_[1] = {calibration.M2.clone(), calibration.D2.clone(), rvec, calibration.T.clone(), size};
  for (int camera = 0; camera < 2; ++camera) {
    background_[camera] = MakeBackground(camera, false);
    background_with_hand_[camera] = MakeBackground(camera, options_.hand);
  }
  noise_bank_.create(size.height + kNoiseRows, size.width, CV_16S);
  cv::RNG rng(0x5eed);
  rng.fill(noise_bank_, cv::RNG::NORMAL, 0.0, std::max(options_.noise_sigma, 0.0));
}

cv::Mat SyntheticRenderer::MakeBackground(int camera, bool with_hand) const {
  const SyntheticView& view = views_[camera];
  cv::Mat image(view.size, CV_8UC1);
  for (int v = 0; v < image.rows; ++v) {
    uchar* row = image.ptr<uchar>(v);
    for (int u = 0; u < image.cols; ++u) {
      row[u] = cv::saturate_cast<uchar>(kWallGrey * Lighting({double(u), double(v)}, view.size));
    }
  }
  if (options_.clutter) {
    FillProjected(image, view, WallRectangle(-0.95, -0.40, -0.70, -0.15), 35);
    FillProjected(image, view, WallRectangle(0.92, -0.55, 1.02, 0.10), 28);
    FillProjected(image, view, WallDisc(0.85, 0.30, 0.10), 45);
    FillProjected(image, view, WallRectangle(-0.80, 0.30, -0.55, 0.42), 60);
  }
  if (with_hand) {
    FillProjected(image, view, PalmRectangle(-0.062, -0.032, 0.050, 0.040), kSkinGrey);
    FillProjected(image, view, PalmRectangle(-0.050, -0.042, 0.052, 0.046), kSkinGrey);
    FillProjected(image, view, PalmRectangle(-0.300, -0.050, -0.060, 0.055), kSleeveGrey);
  }
  if (options_.blur_sigma > 0) {
    cv::GaussianBlur(image, image, cv::Size(0, 0), options_.blur_sigma, options_.blur_sigma);
  }
  return image;
}

void SyntheticRenderer::DrawFingers(const SyntheticScene& scene, int camera, cv::Mat& image) const {
  const SyntheticView& view = views_[camera];
  const Eigen::Isometry3d camera_from_palm = SyntheticPalmFromCamera().inverse();
  const double f = view.K.at<double>(0, 0);
  for (const MarkerPose& marker : scene.markers) {
    const auto it = Knuckles().find(marker.finger);
    if (it == Knuckles().end()) continue;
    const Eigen::Vector3d k = camera_from_palm * it->second;
    const std::vector<cv::Point2d> px = ProjectThrough(
        view,
        {{k.x(), k.y(), k.z()}, {marker.center_m[0], marker.center_m[1], marker.center_m[2]}});
    const double light = Lighting(px[1], view.size);
    const int thickness =
        std::max(1, static_cast<int>(std::lround(kFingerWidthM * f / marker.center_m[2])));
    cv::line(image, cv::Point(int(std::lround(px[0].x * 16)), int(std::lround(px[0].y * 16))),
             cv::Point(int(std::lround(px[1].x * 16)), int(std::lround(px[1].y * 16))),
             cv::Scalar(kSkinGrey * light), thickness, cv::LINE_AA, 4);
  }
}

void SyntheticRenderer::DrawMarker(const MarkerPose& marker, int camera, cv::Mat& image) const {
  const SyntheticView& view = views_[camera];
  const cv::Vec3d e1 = marker.up, e2 = marker.normal.cross(marker.up);
  const auto at = [&](double radius, double angle) {
    const cv::Vec3d p = marker.center_m + radius * (std::cos(angle) * e1 + std::sin(angle) * e2);
    return cv::Point3d(p[0], p[1], p[2]);
  };
  std::vector<cv::Point3d> patch, polygon;
  for (int k = 0; k < 64; ++k)
    patch.push_back(at(options_.marker.patch_diameter_m / 2, 2 * kPi * k / 64));
  const int edges = std::max(3, marker.edges);
  constexpr int kSteps = 4;
  for (int k = 0; k < edges; ++k) {
    const cv::Point3d a = at(options_.marker.polygon_circumradius_m, 2 * kPi * k / edges);
    const cv::Point3d b = at(options_.marker.polygon_circumradius_m, 2 * kPi * (k + 1) / edges);
    for (int s = 0; s < kSteps; ++s) polygon.push_back(a + (b - a) * (double(s) / kSteps));
  }
  const std::vector<cv::Point2d> patch_px = ProjectThrough(view, patch);
  const cv::Rect roi = BoundsOf(patch_px, 2, image.size());
  if (roi.empty()) return;
  const cv::Point2d centre_px = ProjectThrough(view, {at(0, 0)})[0];
  const double light = Lighting(centre_px, view.size);
  const RasterLayer white{{patch_px}, std::min(250.0, kPatchGrey * light)};
  const RasterLayer black{{ProjectThrough(view, polygon)}, kInkGrey * light};
  PaintCoverage(image, roi, {white, black});
  BlurRegion(image, roi, options_.blur_sigma);
}

void SyntheticRenderer::DrawScene(const SyntheticScene& scene, int camera, cv::Mat& out) const {
  const bool plain = scene.board.has_value();
  (plain ? background_ : background_with_hand_)[camera].copyTo(out);
  if (!plain && options_.hand) DrawFingers(scene, camera, out);
  std::vector<const MarkerPose*> order;
  for (const MarkerPose& m : scene.markers) order.push_back(&m);
  std::sort(order.begin(), order.end(), [](const MarkerPose* a, const MarkerPose* b) {
    return a->center_m[2] > b->center_m[2];
  });
  for (const MarkerPose* m : order) DrawMarker(*m, camera, out);
  if (scene.board) {
    DrawBoard(out, views_[camera], *scene.board, BoardGeometry{}, options_.blur_sigma);
  }
}

cv::Rect SyntheticRenderer::SceneBounds(const SyntheticScene& scene, int camera) const {
  const SyntheticView& view = views_[camera];
  if (scene.board) return cv::Rect(cv::Point(0, 0), view.size);
  const Eigen::Isometry3d camera_from_palm = SyntheticPalmFromCamera().inverse();
  std::vector<cv::Point3d> points;
  for (const MarkerPose& marker : scene.markers) {
    const double r = options_.marker.patch_diameter_m / 2 + 0.003;
    for (const cv::Vec3d& d : {cv::Vec3d(r, 0, 0), cv::Vec3d(-r, 0, 0), cv::Vec3d(0, r, 0),
                               cv::Vec3d(0, -r, 0), cv::Vec3d(0, 0, r), cv::Vec3d(0, 0, -r)}) {
      const cv::Vec3d p = marker.center_m + d;
      points.emplace_back(p[0], p[1], p[2]);
    }
    const auto knuckle = Knuckles().find(marker.finger);
    if (options_.hand && knuckle != Knuckles().end()) {
      const Eigen::Vector3d k = camera_from_palm * knuckle->second;
      points.emplace_back(k.x(), k.y(), k.z());
    }
  }
  if (points.empty()) return {};
  const double f = view.K.at<double>(0, 0);
  const int margin = static_cast<int>(std::ceil(kFingerWidthM * f / 0.3)) + 4;
  return BoundsOf(ProjectThrough(view, points), margin, view.size);
}

void SyntheticRenderer::DrawExposure(const std::vector<SyntheticScene>& scenes, int camera,
                                     cv::Mat& out) const {
  DrawScene(scenes.front(), camera, out);
  if (scenes.size() == 1) return;
  cv::Rect roi;
  for (const SyntheticScene& scene : scenes) roi |= SceneBounds(scene, camera);
  roi &= cv::Rect(cv::Point(0, 0), out.size());
  if (roi.empty()) return;
  cv::Mat sum;
  out(roi).convertTo(sum, CV_32F);
  cv::Mat drawn;
  for (size_t k = 1; k < scenes.size(); ++k) {
    DrawScene(scenes[k], camera, drawn);
    cv::accumulate(drawn(roi), sum);
  }
  sum.convertTo(out(roi), CV_8U, 1.0 / static_cast<double>(scenes.size()));
}

void SyntheticRenderer::AddNoise(cv::RNG& rng, cv::Mat& out) const {
  if (options_.noise_sigma > 0) {
    const size_t span = static_cast<size_t>(kNoiseRows) * noise_bank_.cols;
    const size_t offset = static_cast<size_t>(rng.uniform(0, static_cast<int>(span)));
    const cv::Mat noise(out.rows, out.cols, CV_16S,
                        const_cast<int16_t*>(noise_bank_.ptr<int16_t>()) + offset);
    cv::add(out, noise, out, cv::noArray(), CV_8U);
  }
}

void SyntheticRenderer::RenderView(const SyntheticScene& scene, int camera, cv::RNG& rng,
                                   cv::Mat& out) const {
  DrawScene(scene, camera, out);
  AddNoise(rng, out);
}

void SyntheticRenderer::Render(const SyntheticScene& scene, uint64_t seed, cv::Mat& left,
                               cv::Mat& right) const {
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 0x1234567ULL);
  RenderView(scene, 0, rng, left);
  RenderView(scene, 1, rng, right);
}

void SyntheticRenderer::RenderExposure(const std::vector<SyntheticScene>& left_scenes,
                                       const std::vector<SyntheticScene>& right_scenes,
                                       uint64_t seed, cv::Mat& left, cv::Mat& right) const {
  if (left_scenes.empty() || right_scenes.empty())
    throw std::invalid_argument("SyntheticRenderer::RenderExposure: each camera needs a scene");
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 0x1234567ULL);
  DrawExposure(left_scenes, 0, left);
  AddNoise(rng, left);
  DrawExposure(right_scenes, 1, right);
  AddNoise(rng, right);
}

}  // namespace teleop::vision
