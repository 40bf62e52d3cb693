#include "calibration_runs.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "calibration_internal.h"

namespace biax::calibrate {
namespace {

// One experiment's run of one request.
struct Job {
  std::size_t point, experiment;
  GridCurves curves;
  std::string error;
  bool reused = false;
  double seconds = 0;
};

// Each request's record and residuals from its jobs.
std::vector<RunResult> collect_results(const std::vector<RunRequest>& requests, const std::vector<Job>& jobs,
                                       const std::vector<GridCurves>& experiments, const ResidualOptions& residual,
                                       int iteration, std::size_t first_index) {
  std::vector<RunResult> results(requests.size());
  for (std::size_t p = 0; p < requests.size(); ++p) {
    RunRecord& record = results[p].record;
    record.index = static_cast<int>(first_index + p);
    record.iteration = iteration;
    record.parameters = natural_parameters(requests[p].u);
    record.replicate = requests[p].replicate;
    record.reused = true;
    for (const Job& job : jobs) {
      if (job.point != p) continue;
      record.seconds += job.seconds;
      record.reused = record.reused && job.reused;
      if (!job.error.empty()) {
        record.status = "failed: " + job.error;
        continue;
      }
      const auto r = residual_vector(job.curves, experiments[job.experiment], residual);
      results[p].residuals.insert(results[p].residuals.end(), r.begin(), r.end());
    }
  }
  return results;
}

}  // namespace

std::vector<RunResult> ModelRunner::run(const std::vector<RunRequest>& requests, int iteration, std::size_t first_index) const {
  std::vector<Job> jobs;
  for (std::size_t p = 0; p < requests.size(); ++p)
    for (std::size_t e = 0; e < experiments_.size(); ++e) jobs.push_back({p, e, {}, {}, false, 0});
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t j; (j = next.fetch_add(1)) < jobs.size();) {
      Job& job = jobs[j];
      const int replicate = requests[job.point].replicate;
      const std::vector<double> parameters = natural_parameters(requests[job.point].u);
      const auto start = std::chrono::steady_clock::now();
      try {
        if (store_) {
          if (auto stored = store_->load(parameters, job.experiment, replicate)) {
            job.curves = std::move(*stored);
            job.reused = true;
            continue;
          }
        }
        job.curves = replicate == 0 ? model_(parameters, job.experiment) : (*replicates_)(parameters, job.experiment, replicate);
        job.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (store_) store_->save(parameters, job.experiment, job.curves, job.seconds, replicate);
      } catch (const std::exception& e) {
        job.error = e.what();
      }
    }
  };
  const int threads = std::max(1, std::min<int>(options_.parallel_runs, static_cast<int>(jobs.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return collect_results(requests, jobs, experiments_, options_.residual, iteration, first_index);
}

}  // namespace biax::calibrate
