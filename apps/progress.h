#pragma once
// A single updating progress line on stderr for the long stages of the CLI
// ("graspability: search 45% (1234/2700)"), drawn only when stderr is a
// terminal and --quiet is not given, at most ~10 times a second, and cleared
// when the work ends (or the object is destroyed, e.g. on an error), so that
// the messages and results that follow start on a clean line.

#include <graspability/progress.h>

#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <iostream>
#include <ostream>
#include <string>
#include <utility>

namespace graspability::cli {

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;

  /// Draws on `out` when `enabled`; `now` is the clock (replaceable in tests).
  ProgressLine(std::ostream& out, bool enabled, std::function<Clock::time_point()> now = Clock::now)
      : out_(out), enabled_(enabled), now_(std::move(now)) {}

  /// The line of the CLI: on stderr, if it is a terminal and not `quiet`.
  static bool stderrWanted(bool quiet) { return !quiet && ::isatty(::fileno(stderr)) == 1; }

  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { clear(); }

  /// A callback for the library (ProgressCallback) that updates this line;
  /// empty (no reporting at all) when the line is disabled.
  ProgressCallback callback() {
    if (!enabled_) return {};
    return [this](const char* stage, std::size_t done, std::size_t total) {
      update(stage, done, total);
    };
  }

  /// Redraws the line if the stage changed or at least 100 ms passed since
  /// the last drawing (the percentage is floor(100·done/total)).
  void update(const char* stage, std::size_t done, std::size_t total) {
    if (!enabled_) return;
    const Clock::time_point t = now_();
    const std::string name = stage ? stage : "";
    if (shown_ && name == stage_ && t - last_ < std::chrono::milliseconds(100)) return;
    stage_ = name;
    last_ = t;
    const std::size_t percent = total == 0 ? 100 : (done >= total ? 100 : done * 100 / total);
    std::string text = "graspability: " + name + " " + std::to_string(percent) + "% (" +
                       std::to_string(done) + "/" + std::to_string(total) + ")";
    const std::size_t length = text.size();
    if (length < width_) text.append(width_ - length, ' ');  // cover a longer previous line
    out_ << '\r' << text << std::flush;
    width_ = length;
    shown_ = true;
  }

  /// Erases the line (if one is shown) and returns the cursor to column 0.
  void clear() {
    if (!shown_) return;
    out_ << '\r' << std::string(width_, ' ') << '\r' << std::flush;
    shown_ = false;
    width_ = 0;
    stage_.clear();
  }

 private:
  std::ostream& out_;
  bool enabled_;
  std::function<Clock::time_point()> now_;
  bool shown_ = false;
  std::string stage_;
  Clock::time_point last_{};
  std::size_t width_ = 0;  ///< characters of the text on screen
};

}  // namespace graspability::cli
