#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace teleop::common {

/// A one-line progress display for long command-line runs, e.g.
/// "track: 120/390 frames (30.8%), 45.2 frames/s, 6 s left", redrawn in place (carriage
/// return) at most every kRedrawInterval. Quiet (writes nothing at all) unless its stream
/// is a terminal, so pipes, files and tests never see it.
class Progress {
 public:
  static constexpr std::chrono::milliseconds kRedrawInterval{100};

  /// On std::cerr, shown only if stderr is a terminal (isatty). `total` <= 0: unknown.
  /// `unit` names the items ("frames"), may be empty.
  Progress(std::string label, int64_t total, std::string unit = "");
  /// On `out`, shown only if `is_terminal` (a test passes both).
  Progress(std::string label, int64_t total, std::string unit, std::ostream& out, bool is_terminal);
  /// Finish().
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `done` items are finished; redraws if the last draw is kRedrawInterval old, or on the
  /// first and the last (done == total) item.
  void Update(int64_t done);
  /// One more item is finished.
  void Step() { Update(done_ + 1); }
  /// Draws the final state and ends the line, if anything was drawn. Idempotent.
  void Finish();
  /// Erases the drawn line so that another message can be written on stderr; the next
  /// Update draws again.
  void ClearLine();

  /// Whether anything is drawn at all (the stream is a terminal).
  bool shown() const { return shown_; }
  int64_t done() const { return done_; }

  /// The line's text for `done` of `total` items after `elapsed_s` seconds: the count (and
  /// percentage when total > 0), the rate, and the time left (or, once done == total, the
  /// time taken). No control characters.
  static std::string Format(const std::string& label, int64_t done, int64_t total,
                            const std::string& unit, double elapsed_s);
  /// "42 s", "1:05", "1:02:03" (rounded to whole seconds).
  static std::string FormatDuration(double seconds);

 private:
  void Draw();

  std::string label_, unit_;
  int64_t total_;
  std::ostream& out_;
  bool shown_;
  int64_t done_ = 0;
  bool drawn_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

/// Whether standard error is a terminal (isatty(STDERR_FILENO)).
bool StderrIsTerminal();
/// Whether standard output is a terminal (isatty(STDOUT_FILENO)).
bool StdoutIsTerminal();

}  // namespace teleop::common
