// Stage timings of the image half of tracking on a 2048 x 2048 sample frame (~2645 stickers):
// decode-only JPEG and PNG (the floor), plain cv::HoughCircles (the baseline), then each stage of
// detect_stickers and measure_dots. Run: build/bench/tracking_bench --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true (medians are what we report). Threads: OMP_NUM_THREADS
// and OpenCV's own pool both follow the machine (2 cores here).
#include <benchmark/benchmark.h>

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "biax/tracking/refine.h"

namespace {

using namespace biax::tracking;

const std::string kFrame = std::string(BIAX_SOURCE_DIR) + "/sample_frames/disks/frame_00000.jpg";

const std::vector<uchar>& jpeg_bytes() {
  static std::vector<uchar> bytes = [] {
    std::ifstream in(kFrame, std::ios::binary);
    return std::vector<uchar>(std::istreambuf_iterator<char>(in), {});
  }();
  return bytes;
}
const cv::Mat& frame() {
  static cv::Mat m = cv::imdecode(jpeg_bytes(), cv::IMREAD_COLOR);
  return m;
}
const std::vector<uchar>& png_bytes() {
  static std::vector<uchar> bytes = [] {
    std::vector<uchar> b;
    cv::imencode(".png", frame(), b, {cv::IMWRITE_PNG_COMPRESSION, 3});
    return b;
  }();
  return bytes;
}
StickerGeometry geometry() { return {0.8 * 0.003 * 2048 / 0.35, 0.8 * 0.005 * 2048 / 0.35, 2048 / 350.0}; }

void BM_DecodeJpeg(benchmark::State& s) {
  for (auto _ : s) benchmark::DoNotOptimize(cv::imdecode(jpeg_bytes(), cv::IMREAD_COLOR));
}
void BM_DecodePng(benchmark::State& s) {
  for (auto _ : s) benchmark::DoNotOptimize(cv::imdecode(png_bytes(), cv::IMREAD_COLOR));
}
// Baseline: what a plain imfindcircles-like call costs: HoughCircles on the full-resolution
// grey frame over the whole radius range (and what it finds: see the counter).
void BM_PlainHoughCircles(benchmark::State& s) {
  cv::Mat gray;
  cv::cvtColor(frame(), gray, cv::COLOR_BGR2GRAY);
  std::vector<cv::Vec3f> c;
  for (auto _ : s) {
    cv::HoughCircles(gray, c, cv::HOUGH_GRADIENT, 1, 20, 80, 20, 10, 30);
    benchmark::DoNotOptimize(c.data());
  }
  s.counters["circles"] = static_cast<double>(c.size());
}
void BM_StickerGray(benchmark::State& s) {
  cv::Mat g;
  for (auto _ : s) sticker_gray(frame(), g);
}
void BM_Candidates(benchmark::State& s, const char* method, const char* hough, const char* fallback = "distance") {
  cv::Mat g;
  sticker_gray(frame(), g);
  DetectOptions o;
  o.fallback = fallback;
  o.candidates = method;
  o.hough_method = hough;
  std::vector<Feature> c;
  for (auto _ : s) c = find_candidates(g, geometry(), o);
  s.counters["candidates"] = static_cast<double>(c.size());
}
void BM_Refine(benchmark::State& s) {
  cv::Mat g;
  sticker_gray(frame(), g);
  DetectOptions o;
  std::vector<double> err;
  const auto c = find_candidates(g, geometry(), o, &err);
  for (auto _ : s) {
    int ok = 0;
#pragma omp parallel for schedule(dynamic, 32) reduction(+ : ok)
    for (int i = 0; i < static_cast<int>(c.size()); ++i) {
      const auto k = static_cast<std::size_t>(i);
      ok += refine_sticker(g, c[k].x, c[k].y, c[k].r, o, err[k]).ok;
    }
    benchmark::DoNotOptimize(ok);
  }
}
void BM_DetectStickers(benchmark::State& s) {
  std::vector<Feature> f;
  for (auto _ : s) f = detect_stickers(frame(), 0, geometry(), DetectOptions{});
  s.counters["stickers"] = static_cast<double>(f.size());
}
// The radius correction alone (detect.radius_method): class_profile fits 32 stickers per class
// (and 32 for the blur), profile every sticker; from the crossing radii of detect_stickers.
void BM_CorrectRadii(benchmark::State& s, RadiusMethod method) {
  DetectOptions crossing;
  crossing.radius_method = RadiusMethod::crossing;
  const auto f0 = detect_stickers(frame(), 0, geometry(), crossing);
  cv::Mat g;
  sticker_gray(frame(), g);
  DetectOptions o;
  o.radius_method = method;
  for (auto _ : s) {
    auto f = f0;
    benchmark::DoNotOptimize(correct_radii(g, f, o));
  }
}
void BM_MeasureDots(benchmark::State& s) {
  const auto f0 = detect_stickers(frame(), 0, geometry(), DetectOptions{});
  for (auto _ : s) {
    auto f = f0;
    measure_dots(frame(), f, DotOptions{});
    benchmark::DoNotOptimize(f.data());
  }
}
void BM_EstimateGeometry(benchmark::State& s) {
  StickerGeometry g;
  for (auto _ : s) g = estimate_sticker_geometry({frame()}, DetectOptions{});
  s.counters["small_px"] = g.small_radius_px;
  s.counters["big_px"] = g.big_radius_px;
}
// Everything the image half does to one JPEG frame: decode, detect, dots.
void BM_DecodeDetectDots(benchmark::State& s) {
  for (auto _ : s) {
    const cv::Mat m = cv::imdecode(jpeg_bytes(), cv::IMREAD_COLOR);
    auto f = detect_stickers(m, 0, geometry(), DetectOptions{});
    measure_dots(m, f, DotOptions{});
    benchmark::DoNotOptimize(f.data());
  }
}

BENCHMARK(BM_DecodeJpeg)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DecodePng)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlainHoughCircles)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_StickerGray)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Candidates, blobs, "blobs", "gradient")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Candidates, blobs_hough_fallback, "blobs", "gradient", "hough")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Candidates, blobs_no_fallback, "blobs", "gradient", "none")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Candidates, hough_gradient, "hough", "gradient")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK_CAPTURE(BM_Candidates, hough_gradient_alt, "hough", "gradient_alt")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_Refine)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DetectStickers)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectRadii, class_profile, RadiusMethod::class_profile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectRadii, profile, RadiusMethod::profile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeasureDots)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EstimateGeometry)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DecodeDetectDots)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
