#pragma once
// A one-line terminal progress bar on stderr for long runs: fraction, a caller's status text
// (e.g. "eps_s 12.3 %  q/p 0.41") and an ETA. Silent when stderr is not a terminal, so logs and
// CI output stay clean; redraws at most ~5 times a second so it costs nothing in a hot loop.
#include <chrono>
#include <functional>
#include <string>

namespace biax {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, double total = 1.0);
  ProgressBar(std::string label, double total, bool enabled);
  ~ProgressBar();
  // `done` in the same units as `total`.
  void update(double done, const std::string& status = "");
  void finish(const std::string& status = "");
  bool enabled() const { return enabled_; }
  // Called on every update() (done, status), drawn or not, whether or not the bar is shown, and
  // once by finish() with done == total: a library caller's progress (the Python module's
  // callback), which can rely on seeing each phase end. It may throw to stop the work.
  void set_observer(std::function<void(double done, const std::string& status)> observer) {
    observer_ = std::move(observer);
  }

 private:
  void draw(double done, const std::string& status);
  std::string label_;
  double total_;
  bool enabled_;
  bool finished_ = false;
  std::function<void(double, const std::string&)> observer_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// "1 h 02 min", "3 min 05 s", "12 s".
std::string format_duration(double seconds);

}  // namespace biax
