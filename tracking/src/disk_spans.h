#pragma once
// Internal to tracking/src: a discrete disk around a pixel, the pixels whose centres lie within
// `radius` of it, as a half-width per row offset. Built once per sticker for each radius in use,
// so the sweeps over it do no per-row square root, std::ceil or std::floor (library calls on the
// x86-64 baseline; in the dots' sweeps they took a fifth of the time).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

namespace biax::tracking::detail {

struct Disk {
  int rows = 0;                // row offsets -rows .. rows (-1: empty)
  std::array<int, 512> half;   // half-width at |row offset| (0 .. rows filled)
  explicit Disk(double radius) {
    rows = std::clamp(static_cast<int>(radius), -1, static_cast<int>(half.size()) - 1);
    for (int dy = 0; dy <= rows; ++dy) half[static_cast<std::size_t>(dy)] = static_cast<int>(std::sqrt(radius * radius - dy * dy));
  }
  int half_width(int dy) const { return half[static_cast<std::size_t>(std::abs(dy))]; }
};

}  // namespace biax::tracking::detail
