#include "vision/marker_sheet.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace teleop::vision {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPageW = 297.0, kPageH = 210.0;          // mm, A4 landscape
constexpr double kBoardX = 8.0, kBoardY = 22.0;           // top-left of the squares, mm
constexpr double kColumnX = 277.0, kFirstMarkerY = 38.0;  // marker column, mm
constexpr double kMarkerPitch = 43.0, kTextMm = 2.5, kLabelMm = 2.1, kTitleMm = 3.4;

/// The sheet's content as simple mm primitives, drawn by both back ends.
struct Sheet {
  struct Text { double x, y, size; std::string text; };
  std::vector<std::vector<cv::Point2d>> black;  ///< filled black polygons
  struct Circle { double x, y, r; };
  std::vector<Circle> cut_circles;             ///< thin grey outlines
  std::vector<std::pair<cv::Point2d, cv::Point2d>> lines;  ///< 0.3 mm black lines
  std::vector<Text> texts;
};

std::string Mm(double v) {
  std::ostringstream out;
  out << std::setprecision(4) << v;
  return out.str();
}

Sheet Layout(const MarkerSheetOptions& o) {
  const BoardGeometry& b = o.board;
  const double s = b.square_m * 1000.0;
  const double board_w = (b.cols + 1) * s, board_h = (b.rows + 1) * s;
  if (kBoardX + board_w > kColumnX - 16.0 || kBoardY + board_h > kPageH - 10.0) {
    throw std::invalid_argument("the calibration board does not fit on an A4 sheet");
  }
  if (o.markers.size() > 4) throw std::invalid_argument("at most 4 markers fit on the sheet");
  if (o.geometry.patch_diameter_m * 1000.0 > 30.0) throw std::invalid_argument("marker patch too large for the sheet");
  Sheet sheet;
  sheet.texts.push_back({kBoardX, 9.0, kTitleMm, "bh4-teleop markers and calibration board - print at 100% (no scaling)"});
  for (int iy = 0; iy <= b.rows; ++iy) {
    for (int ix = 0; ix <= b.cols; ++ix) {
      if ((ix + iy) % 2 != 0) continue;
      const double x = kBoardX + ix * s, y = kBoardY + iy * s;
      sheet.black.push_back({{x, y}, {x + s, y}, {x + s, y + s}, {x, y + s}});
    }
  }
  sheet.texts.push_back({kBoardX, kBoardY + board_h + 7.0, kTextMm,
                         "calibration board: " + std::to_string(b.cols) + "x" + std::to_string(b.rows) +
                             " inner corners, " + Mm(s) + " mm squares, " + Mm(board_w) + " x " + Mm(board_h) +
                             " mm (keep a white border)"});
  // 100 mm check bar with 10 mm ticks.
  const double bar_x = 180.0, bar_y = 14.0;
  sheet.lines.push_back({{bar_x, bar_y}, {bar_x + 100.0, bar_y}});
  for (int k = 0; k <= 10; ++k) {
    sheet.lines.push_back({{bar_x + 10.0 * k, bar_y - (k % 5 == 0 ? 2.5 : 1.5)}, {bar_x + 10.0 * k, bar_y}});
  }
  sheet.texts.push_back({bar_x, bar_y + 4.0, kTextMm, "this bar must measure 100 mm"});
  const double radius = o.geometry.polygon_circumradius_m * 1000.0;
  const double patch = o.geometry.patch_diameter_m * 1000.0;
  for (size_t i = 0; i < o.markers.size(); ++i) {
    const double cx = kColumnX, cy = kFirstMarkerY + kMarkerPitch * i;
    sheet.cut_circles.push_back({cx, cy, patch / 2});
    std::vector<cv::Point2d> polygon;
    const int n = std::max(3, o.markers[i].edges);
    for (int k = 0; k < n; ++k) {
      const double a = -kPi / 2 + 2 * kPi * k / n;  // first vertex up
      polygon.emplace_back(cx + radius * std::cos(a), cy + radius * std::sin(a));
    }
    sheet.black.push_back(polygon);
    const double tx = cx - 14.0, ty = cy + patch / 2 + 4.0;
    sheet.texts.push_back({tx, ty, kLabelMm, o.markers[i].finger + ": " + std::to_string(n) + " edges"});
    sheet.texts.push_back({tx, ty + 3.5, kLabelMm, "polygon R " + Mm(radius) + " mm"});
    sheet.texts.push_back({tx, ty + 7.0, kLabelMm, "patch " + Mm(patch) + " mm"});
  }
  return sheet;
}

uint32_t Crc32(const unsigned char* data, size_t size, uint32_t crc = 0xFFFFFFFFu) {
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc;
}

void PutBigEndian(std::vector<unsigned char>& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<unsigned char>(v >> shift));
}

/// Inserts a pHYs chunk (pixels per metre) right after the PNG's IHDR chunk.
void AddPngDpi(std::vector<unsigned char>& png, double dpi) {
  constexpr size_t kAfterIhdr = 8 + 25;
  if (png.size() < kAfterIhdr) throw std::runtime_error("PNG encoder produced no image");
  const uint32_t ppm = static_cast<uint32_t>(std::lround(dpi / 0.0254));
  std::vector<unsigned char> chunk;
  PutBigEndian(chunk, 9);
  for (char c : std::string("pHYs")) chunk.push_back(static_cast<unsigned char>(c));
  PutBigEndian(chunk, ppm);
  PutBigEndian(chunk, ppm);
  chunk.push_back(1);  // unit: metre
  PutBigEndian(chunk, Crc32(chunk.data() + 4, chunk.size() - 4) ^ 0xFFFFFFFFu);
  png.insert(png.begin() + kAfterIhdr, chunk.begin(), chunk.end());
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

cv::Mat MarkerSheetImage(const MarkerSheetOptions& options) {
  const Sheet sheet = Layout(options);
  const double px_per_mm = options.dpi / 25.4;
  cv::Mat image(static_cast<int>(std::lround(kPageH * px_per_mm)), static_cast<int>(std::lround(kPageW * px_per_mm)),
                CV_8UC1, cv::Scalar(255));
  constexpr int kShift = 4;
  const auto fixed = [&](cv::Point2d p) {
    return cv::Point(static_cast<int>(std::lround((p.x * px_per_mm - 0.5) * (1 << kShift))),
                     static_cast<int>(std::lround((p.y * px_per_mm - 0.5) * (1 << kShift))));
  };
  for (const Sheet::Circle& c : sheet.cut_circles) {
    cv::circle(image, fixed({c.x, c.y}), static_cast<int>(std::lround((c.r + 0.1) * px_per_mm * (1 << kShift))),
               cv::Scalar(150), std::max(1, static_cast<int>(std::lround(0.2 * px_per_mm))), cv::LINE_AA, kShift);
  }
  for (const auto& polygon : sheet.black) {
    std::vector<cv::Point> pts;
    for (const cv::Point2d& p : polygon) pts.push_back(fixed(p));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(0), cv::LINE_AA, kShift);
  }
  for (const auto& [a, b] : sheet.lines) {
    cv::line(image, fixed(a), fixed(b), cv::Scalar(0), std::max(1, static_cast<int>(std::lround(0.3 * px_per_mm))),
             cv::LINE_AA, kShift);
  }
  for (const Sheet::Text& t : sheet.texts) {
    const double scale = t.size * px_per_mm / 22.0;  // Hershey simplex: ~22 px cap height at scale 1
    cv::putText(image, t.text, cv::Point(static_cast<int>(t.x * px_per_mm), static_cast<int>(t.y * px_per_mm)),
                cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0), std::max(1, static_cast<int>(scale * 1.6)), cv::LINE_AA);
  }
  return image;
}

std::string MarkerSheetSvg(const MarkerSheetOptions& options) {
  const Sheet sheet = Layout(options);
  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kPageW << "mm\" height=\"" << kPageH
      << "mm\" viewBox=\"0 0 " << kPageW << " " << kPageH << "\">\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << kPageW << "\" height=\"" << kPageH << "\" fill=\"white\"/>\n";
  for (const Sheet::Circle& c : sheet.cut_circles) {
    svg << "<circle cx=\"" << Mm(c.x) << "\" cy=\"" << Mm(c.y) << "\" r=\"" << Mm(c.r + 0.1)
        << "\" fill=\"white\" stroke=\"#969696\" stroke-width=\"0.2\"/>\n";
  }
  for (const auto& polygon : sheet.black) {
    svg << "<polygon fill=\"black\" points=\"";
    for (const cv::Point2d& p : polygon) svg << Mm(p.x) << "," << Mm(p.y) << " ";
    svg << "\"/>\n";
  }
  for (const auto& [a, b] : sheet.lines) {
    svg << "<line x1=\"" << Mm(a.x) << "\" y1=\"" << Mm(a.y) << "\" x2=\"" << Mm(b.x) << "\" y2=\"" << Mm(b.y)
        << "\" stroke=\"black\" stroke-width=\"0.3\"/>\n";
  }
  for (const Sheet::Text& t : sheet.texts) {
    svg << "<text x=\"" << Mm(t.x) << "\" y=\"" << Mm(t.y) << "\" font-family=\"sans-serif\" font-size=\""
        << Mm(t.size * 1.4) << "\">" << t.text << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

void WriteMarkerSheet(const std::string& path, const MarkerSheetOptions& options) {
  const std::string lower = Lower(path);
  const auto ends_with = [&](const std::string& ext) {
    return lower.size() > ext.size() && lower.compare(lower.size() - ext.size(), ext.size(), ext) == 0;
  };
  std::vector<unsigned char> bytes;
  if (ends_with(".svg")) {
    const std::string svg = MarkerSheetSvg(options);
    bytes.assign(svg.begin(), svg.end());
  } else if (ends_with(".png")) {
    if (!cv::imencode(".png", MarkerSheetImage(options), bytes)) throw std::runtime_error("cannot encode the PNG sheet");
    AddPngDpi(bytes, options.dpi);
  } else {
    throw std::invalid_argument("marker sheet '" + path + "': the file name must end in .png or .svg");
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace teleop::vision
