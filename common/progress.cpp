#include "common/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <utility>

namespace teleop::common {

bool StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }
bool StdoutIsTerminal() { return ::isatty(STDOUT_FILENO) == 1; }

Progress::Progress(std::string label, int64_t total, std::string unit)
    : Progress(std::move(label), total, std::move(unit), std::cerr, StderrIsTerminal()) {}

Progress::Progress(std::string label, int64_t total, std::string unit, std::ostream& out,
                   bool is_terminal)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      out_(out),
      shown_(is_terminal),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Update(int64_t done) {
  done_ = done;
  if (!shown_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!drawn_ || now - last_draw_ >= kRedrawInterval || (total_ > 0 && done_ >= total_)) Draw();
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  if (!shown_ || !drawn_) return;
  Draw();
  out_ << '\n' << std::flush;
}

void Progress::ClearLine() {
  if (!shown_ || !drawn_ || finished_) return;
  out_ << "\r\x1b[K" << std::flush;
  drawn_ = false;
}

void Progress::Draw() {
  last_draw_ = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(last_draw_ - start_).count();
  // Carriage return, the line, then erase whatever a longer earlier line left.
  out_ << '\r' << Format(label_, done_, total_, unit_, elapsed_s) << "\x1b[K" << std::flush;
  drawn_ = true;
}

std::string Progress::FormatDuration(double seconds) {
  const long long s = std::llround(std::max(0.0, seconds));
  char text[32];
  if (s < 60) {
    std::snprintf(text, sizeof text, "%lld s", s);
  } else if (s < 3600) {
    std::snprintf(text, sizeof text, "%lld:%02lld", s / 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  }
  return text;
}

std::string Progress::Format(const std::string& label, int64_t done, int64_t total,
                             const std::string& unit, double elapsed_s) {
  const std::string items = unit.empty() ? "" : " " + unit;
  char text[96];
  std::string line = label + ": ";
  if (total > 0) {
    std::snprintf(text, sizeof text, "%lld/%lld%s (%.1f%%)", static_cast<long long>(done),
                  static_cast<long long>(total), items.c_str(),
                  100.0 * static_cast<double>(done) / total);
  } else {
    std::snprintf(text, sizeof text, "%lld%s", static_cast<long long>(done), items.c_str());
  }
  line += text;
  if (total > 0 && done >= total) return line + ", took " + FormatDuration(elapsed_s);
  if (done <= 0 || !(elapsed_s > 0)) return line;
  const double rate = static_cast<double>(done) / elapsed_s;
  std::snprintf(text, sizeof text, rate >= 100 ? ", %.0f%s/s" : ", %.1f%s/s", rate, items.c_str());
  line += text;
  if (total > 0) line += ", " + FormatDuration(static_cast<double>(total - done) / rate) + " left";
  return line;
}

}  // namespace teleop::common
