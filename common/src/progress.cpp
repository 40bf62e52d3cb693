#include "biax/common/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace biax {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buf[64];
  const long s = std::lround(seconds);
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ld h %02ld min", s / 3600, (s % 3600) / 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%ld s", s);
  return buf;
}

ProgressBar::ProgressBar(std::string label, double total)
    : ProgressBar(std::move(label), total, ::isatty(STDERR_FILENO) != 0) {}

ProgressBar::ProgressBar(std::string label, double total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled),
      start_(std::chrono::steady_clock::now()), last_draw_(start_ - std::chrono::seconds(1)) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && !finished_) std::fputc('\n', stderr);
}

void ProgressBar::update(double done, const std::string& status) {
  if (observer_) observer_(done, status);
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  draw(done, status);
}

void ProgressBar::finish(const std::string& status) {
  if (finished_) return;
  finished_ = true;
  // The observer always sees the end of the work (done == total), however its caller throttles
  // the updates before it: "phase finished" is a fact, not a sample.
  if (observer_) observer_(total_, status);
  if (!enabled_) return;
  draw(total_, status);
  std::fputc('\n', stderr);
}

void ProgressBar::draw(double done, const std::string& status) {
  const double fraction = total_ > 0 ? std::clamp(done / total_, 0.0, 1.0) : 0.0;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = fraction > 1e-6 ? elapsed * (1.0 - fraction) / fraction : NAN;
  constexpr int kWidth = 28;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r\033[K%s [%s] %5.1f%%  %s  elapsed %s  ETA %s", label_.c_str(), bar.c_str(),
               100.0 * fraction, status.c_str(), format_duration(elapsed).c_str(),
               format_duration(eta).c_str());
  std::fflush(stderr);
}

}  // namespace biax
