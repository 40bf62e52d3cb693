#pragma once
// What track.cpp (options, summary, outputs) and track_frames.cpp (the run) share.
#include <omp.h>

#include <algorithm>
#include <chrono>

#include "biax/tracking/track.h"

namespace biax::tracking::detail {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The worker threads of a run: tracking.threads, or every core OpenMP offers.
inline int worker_count(const TrackOptions& o) { return o.threads > 0 ? o.threads : std::max(1, omp_get_max_threads()); }

}  // namespace biax::tracking::detail
