#pragma once
// Decoding overlapped with processing: each of `threads` workers takes the next frame, decodes
// it and runs a per-frame processor on it (for the tracker: detect -> dots), so while one frame
// is being detected the next one is already being decoded on the other core. Image sequences
// are decoded by the workers themselves (random access); a video is decoded by one producer
// thread into a small bounded queue that the workers drain. Results come back in frame order.
// Workers run their OpenMP regions single-threaded (the parallelism is across frames).
// An exception in any worker stops the others and is rethrown to the caller.
#include <functional>
#include <vector>

#include "biax/tracking/features.h"
#include "biax/tracking/frames.h"

namespace biax::tracking {

// Features of one decoded frame; `seconds` receives named stage timings to be summed.
struct FrameOutput {
  std::vector<Feature> features;
  double stage_seconds[4] = {0, 0, 0, 0};  // the processor's own stages (e.g. detect, dots)
};
using FrameProcessor = std::function<FrameOutput(const DecodedFrame&)>;

struct FramePipelineResult {
  std::vector<long long> frames;                  // frame numbers in order
  std::vector<std::string> names;                 // file names in order
  std::vector<std::string> corrupt_data;          // per frame: libjpeg's warning, empty when intact
  std::vector<std::vector<Feature>> features;     // per frame
  double decode_seconds = 0;                      // summed over workers (CPU time in decode)
  double stage_seconds[4] = {0, 0, 0, 0};         // summed over workers
  double wall_seconds = 0;
};

// `processor` may be empty: decode only (the throughput floor). `on_frame(done, total)` is
// called from worker threads after each frame (for progress), total may be 0 for a video.
FramePipelineResult run_frame_pipeline(FrameSource& source, const FrameProcessor& processor,
                                       int threads,
                                       const std::function<void(std::size_t, std::size_t)>& on_frame = {});

}  // namespace biax::tracking
