#include "biax/tracking/frame_pipeline.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace biax::tracking {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Collected {
  long long frame;
  std::string name;
  std::string corrupt_data;
  FrameOutput output;
};

// What the workers share: the frames' outputs by index, the first error (which stops them all),
// the count of frames done and the summed timings. One mutex guards it and the video queue.
struct SharedRun {
  FrameSource& source;
  const FrameProcessor& processor;
  const std::function<void(std::size_t, std::size_t)>& on_frame;
  std::mutex mutex;
  std::map<std::size_t, Collected> collected;
  std::exception_ptr error;
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> done{0};
  double decode_seconds = 0, stage_seconds[4] = {0, 0, 0, 0};

  SharedRun(FrameSource& s, const FrameProcessor& p, const std::function<void(std::size_t, std::size_t)>& f)
      : source(s), processor(p), on_frame(f) {}

  void fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!error) error = e;
    stop = true;
  }
  void finish_frame(const DecodedFrame& frame, double decode_s) {
    Collected c{frame.frame, frame.name, frame.corrupt_data, {}};
    if (processor) c.output = processor(frame);
    {
      std::lock_guard<std::mutex> lock(mutex);
      decode_seconds += decode_s;
      for (int k = 0; k < 4; ++k) stage_seconds[k] += c.output.stage_seconds[k];
      collected.emplace(frame.index, std::move(c));
    }
    const std::size_t n = ++done;
    if (on_frame) on_frame(n, source.size());
  }
};

// Image files: each worker reads the next unread frame itself.
void run_random_access(SharedRun& run, int threads) {
  std::vector<std::thread> workers;
  std::atomic<std::size_t> next{0};
  const std::size_t total = run.source.size();
  for (int w = 0; w < threads; ++w)
    workers.emplace_back([&] {
      omp_set_num_threads(1);
      try {
        for (std::size_t i; !run.stop && (i = next++) < total;) {
          const auto t0 = Clock::now();
          DecodedFrame frame = run.source.read(i);
          run.finish_frame(frame, since(t0));
        }
      } catch (...) {
        run.fail(std::current_exception());
      }
    });
  for (auto& w : workers) w.join();  // `next` and `total` live in this scope
}

// A video: one producer decodes in order into a bounded queue, the workers take from it.
void run_sequential(SharedRun& run, int threads) {
  std::vector<std::thread> workers;
  std::deque<std::pair<DecodedFrame, double>> queue;
  std::condition_variable not_empty, not_full;
  bool finished = false;
  const std::size_t capacity = 2 * static_cast<std::size_t>(threads);
  std::thread producer([&] {
    try {
      for (;;) {
        const auto t0 = Clock::now();
        DecodedFrame frame;
        const bool ok = !run.stop && run.source.next(frame);
        const double dt = since(t0);
        std::unique_lock<std::mutex> lock(run.mutex);
        if (!ok) break;
        not_full.wait(lock, [&] { return queue.size() < capacity || run.stop; });
        if (run.stop) break;
        queue.emplace_back(std::move(frame), dt);
        not_empty.notify_one();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(run.mutex);
      if (!run.error) run.error = std::current_exception();
      run.stop = true;
    }
    std::lock_guard<std::mutex> lock(run.mutex);
    finished = true;
    not_empty.notify_all();
  });
  for (int w = 0; w < threads; ++w)
    workers.emplace_back([&] {
      omp_set_num_threads(1);
      try {
        for (;;) {
          std::pair<DecodedFrame, double> item;
          {
            std::unique_lock<std::mutex> lock(run.mutex);
            not_empty.wait(lock, [&] { return !queue.empty() || finished || run.stop; });
            if (run.stop || queue.empty()) break;
            item = std::move(queue.front());
            queue.pop_front();
            not_full.notify_one();
          }
          run.finish_frame(item.first, item.second);
        }
      } catch (...) {
        run.fail(std::current_exception());
        std::lock_guard<std::mutex> lock(run.mutex);
        not_full.notify_all();
        not_empty.notify_all();
      }
    });
  producer.join();
  for (auto& w : workers) w.join();  // before the queue and condition variables go out of scope
}

// The frames' outputs in frame order, and the timings.
FramePipelineResult assemble(SharedRun& run) {
  FramePipelineResult result;
  for (auto& [index, c] : run.collected) {
    result.frames.push_back(c.frame);
    result.names.push_back(std::move(c.name));
    result.corrupt_data.push_back(std::move(c.corrupt_data));
    result.features.push_back(std::move(c.output.features));
  }
  result.decode_seconds = run.decode_seconds;
  for (int k = 0; k < 4; ++k) result.stage_seconds[k] = run.stage_seconds[k];
  return result;
}

}  // namespace

FramePipelineResult run_frame_pipeline(FrameSource& source, const FrameProcessor& processor,
                                       int threads,
                                       const std::function<void(std::size_t, std::size_t)>& on_frame) {
  const auto t_start = Clock::now();
  threads = std::max(threads, 1);
  SharedRun run(source, processor, on_frame);
  if (source.random_access()) run_random_access(run, threads);
  else run_sequential(run, threads);
  if (run.error) std::rethrow_exception(run.error);
  FramePipelineResult result = assemble(run);
  result.wall_seconds = since(t_start);
  return result;
}

}  // namespace biax::tracking
