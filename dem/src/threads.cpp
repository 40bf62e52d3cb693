// How many threads a step uses (world_internal.h thread_count): the policy, apart from the
// kernels that it schedules.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>

#include "world_internal.h"

namespace biax::dem::detail {
namespace {

// Below this many particles per thread a step runs on fewer threads.
constexpr std::size_t kParticlesPerThread = 256;

// True while the machine is oversubscribed: 1-minute load average above the number of cores
// (entering) or above cores - 1 (staying), read from /proc/loadavg at most every two seconds.
// An OpenMP barrier whose partner thread is waiting for a core costs a scheduler time slice, and
// a step has two: measured here, 2 threads ran 20x slower than 1 at load 4 on 2 cores.
bool machine_oversubscribed() {
  static std::atomic<long long> checked_ms{-1000000};
  static std::atomic<bool> busy{false};
  const long long now = std::chrono::duration_cast<std::chrono::milliseconds>(
                            std::chrono::steady_clock::now().time_since_epoch()).count();
  if (now - checked_ms.load(std::memory_order_relaxed) < 2000) return busy.load(std::memory_order_relaxed);
  checked_ms.store(now, std::memory_order_relaxed);
  double load = 0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = 0;
    std::fclose(f);
  }
  const double cores = omp_get_num_procs();
  const bool was = busy.load(std::memory_order_relaxed);
  busy.store(was ? load > cores - 1 : load > cores, std::memory_order_relaxed);
  return busy.load(std::memory_order_relaxed);
}

}  // namespace

int thread_count(const World& w) {
  // Automatic: small worlds run serially, a parallel region costs more than their whole step, and
  // so does everything on an oversubscribed machine. The results do not depend on the thread
  // count, so this changes nothing but speed (and a resumed run stays bit-identical).
  if (w.options.threads > 0) return w.options.threads;
  if (machine_oversubscribed()) return 1;
  return std::max(1, std::min<int>(omp_get_max_threads(), static_cast<int>(w.size() / kParticlesPerThread)));
}

}  // namespace biax::dem::detail
