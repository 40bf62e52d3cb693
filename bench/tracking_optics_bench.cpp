// Detection accuracy on the supersampled camera (synthetic/supersampled_camera.h: super-sampled
// area integration, defocus + Gaussian PSF in linear light, gamma response, Poisson-Gaussian noise,
// JPEG with or without 4:2:0 chroma), as tables: recall per sub-pixel phase with the stage that
// lost each miss, and the radius bias against blur / contrast / response / JPEG on both cameras.
// Run: build/bench/tracking_optics_bench [phases|radius|all] (bench/tracking_accuracy.sh);
// "phase1 <px/mm> <corners> <jpeg> <frames>" runs one phase case; "rm [frames] [seed]" the r_m
// table (BIAX_RM_ONLY=<jpeg>, BIAX_RM_CAMERA=own|supersampled, BIAX_RM_CHROMA=420|444 select cases;
// BIAX_RM_MINPEAK, BIAX_RM_MINCONF, BIAX_RM_LUMA override dots options; BIAX_RM_VERBOSE lists
// the rods off by > 3 deg or tracked late). BIAX_OC_<FIELD> (GAMMA, BLUR,
// DEFOCUS, ELECTRONS, SCURVE, EXPOSURE, JPEG) override the optics of the phase cases, BIAX_OC_DEBUG
// prints every miss with its candidate and refinement, BIAX_OC_DUMP=<prefix> writes crops of the
// first four.
// Not a Google Benchmark timing: it links the library only for its main.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/camera/camera_model.h"
#include "biax/common/csv.h"
#include "biax/common/srgb.h"
#include "biax/synthetic/evaluate.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/synthetic/render.h"
#include "biax/synthetic/scenario.h"
#include "biax/synthetic/supersampled_camera.h"
#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/refine.h"
#include "biax/tracking/track.h"

namespace {

using namespace biax::synthetic;
using namespace biax::tracking;

// Optional overrides of the optics for exploration: BIAX_OC_<FIELD>=value.
void env_optics(SupersampledCameraOptions& o) {
  auto get = [](const char* k, double& v) { if (const char* e = std::getenv(k)) v = std::atof(e); };
  get("BIAX_OC_GAMMA", o.gamma);
  get("BIAX_OC_BLUR", o.blur_sigma_px);
  get("BIAX_OC_DEFOCUS", o.defocus_radius_px);
  get("BIAX_OC_ELECTRONS", o.electrons_at_white);
  get("BIAX_OC_SCURVE", o.contrast_s);
  get("BIAX_OC_EXPOSURE", o.exposure);
  double q = o.jpeg_quality;
  get("BIAX_OC_JPEG", q);
  o.jpeg_quality = static_cast<int>(q);
}

std::vector<double> tenths() {
  std::vector<double> p;
  for (int i = 0; i < 10; ++i) p.push_back(0.1 * i);
  return p;
}

// Recall per phase (x, y) on dense packings (scenario.h) whose rod centres are snapped to the
// phase grid; misses attributed to the first stage that lost them.
void phases(double scale_px_per_mm, int corners, int jpeg, int frames) {
  const double rs = 0.8 * 3 * scale_px_per_mm, rb = 0.8 * 5 * scale_px_per_mm;
  StickerGeometry geom{rs, rb, scale_px_per_mm};
  DetectOptions opt;
  if (const char* m = std::getenv("BIAX_OC_RADIUS")) opt.radius_method = std::string(m);  // detect.radius_method
  if (const char* v = std::getenv("BIAX_OC_RAYS")) opt.min_valid_ray_fraction = std::atof(v);  // detect.min_valid_ray_fraction
  std::printf("phases: scale %.2f px/mm, corners %d, jpeg %d, stickers r %.2f / %.2f px\n", scale_px_per_mm, corners, jpeg, rs, rb);
  long total[2] = {0, 0}, miss_candidate[2] = {0, 0}, miss_refine[2] = {0, 0}, miss_final[2] = {0, 0};
  std::map<std::pair<int, int>, int> miss_at[2];
  for (int frame = 0; frame < frames; ++frame) {
    ScenarioOptions so;
    so.corners = corners;
    so.frames = 1;
    so.seed = 300 + frame;
    const auto states = make_scenario(so);
    SupersampledLook look;
    look.seed = 60 + frame;
    // BIAX_OC_STICKER=lo: sticker reflectances lo .. lo + 0.02 (default 0.02-0.06), a less dark sticker.
    if (const char* v = std::getenv("BIAX_OC_STICKER")) look.sticker_reflectance_lo = std::atof(v), look.sticker_reflectance_hi = std::atof(v) + 0.02;
    const int side = static_cast<int>(std::lround(350 * scale_px_per_mm));
    auto rods = supersampled_rods_from_states(states, scale_px_per_mm * 1000, 0.35, look);
    snap_phases(rods, tenths());
    SupersampledCameraOptions o;
    o.width_px = o.height_px = side;
    o.electrons_at_white = 600;  // sigma ~5 levels on the faces and stickers
    o.jpeg_quality = jpeg;
    o.seed = 40 + frame;
    env_optics(o);
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat img = render_supersampled(rods, o, frame);
    if (std::getenv("BIAX_OC_TIME")) std::printf("render %.2f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cv::Mat gray;
    sticker_gray(img, gray);
    const auto cands = find_candidates(gray, geom, opt);
    const auto found = detect_stickers(img, frame, geom, opt);
    for (const SupersampledRod& r : rods) {
      const double m = 1.5;  // wholly inside the frame
      if (r.x_px - r.sticker_r_px < m || r.y_px - r.sticker_r_px < m || r.x_px + r.sticker_r_px > side - 1 - m ||
          r.y_px + r.sticker_r_px > side - 1 - m)
        continue;
      const int s = r.size;
      ++total[s];
      if (nearest_feature(found, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) continue;
      const int px = static_cast<int>(std::lround(10 * (r.x_px - std::floor(r.x_px)))) % 10;
      const int py = static_cast<int>(std::lround(10 * (r.y_px - std::floor(r.y_px)))) % 10;
      ++miss_at[s][{px, py}];
      const Feature* c = nearest_feature(cands, r.x_px, r.y_px, 0.5 * r.sticker_r_px);
      if (!c) {
        ++miss_candidate[s];
        if (std::getenv("BIAX_OC_DEBUG")) {
          cv::Mat small, mask, labels, stats, cent;
          cv::resize(gray, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
          const double th = cv::threshold(small, mask, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
          cv::connectedComponentsWithStats(mask, labels, stats, cent, 8, CV_32S);
          const int lx = static_cast<int>(std::lround((r.x_px + 0.5) / 2 - 0.5)), ly = static_cast<int>(std::lround((r.y_px + 0.5) / 2 - 0.5));
          const int l = labels.at<int>(ly, lx);
          cv::Mat only = (labels == l), dist;
          cv::distanceTransform(only, dist, cv::DIST_L2, 3);
          double dmax;
          cv::minMaxLoc(dist, nullptr, &dmax);
          std::printf("no candidate at %.2f %.2f: otsu %.0f label %d w %d h %d area %d dist %.2f (need %.2f)\n", r.x_px, r.y_px, th, l,
                      stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT), stats.at<int>(l, cv::CC_STAT_AREA), dmax, 0.9 * rs / 2);
        }
        continue;
      }
      const RefineResult rr = refine_sticker(gray, c->x, c->y, c->r, opt);
      if (std::getenv("BIAX_OC_DEBUG")) {
        const RefineResult rb4 = refine_sticker(gray, c->x, c->y, c->r, opt, 4.0);
        std::printf("miss at %.2f %.2f r %.2f: cand %.2f %.2f r %.2f; wide ok %d r %.2f res %.3f rays %d c %.0f; band4 ok %d r %.2f res %.3f rays %d\n",
                    r.x_px, r.y_px, r.sticker_r_px, c->x, c->y, c->r, rr.ok, rr.r, rr.edge_residual, rr.valid_rays, rr.contrast,
                    rb4.ok, rb4.r, rb4.edge_residual, rb4.valid_rays);
        if (const char* dump = std::getenv("BIAX_OC_DUMP")) {
          static int k = 0;
          if (k < 4) {
            const cv::Rect box(static_cast<int>(r.x_px) - 30, static_cast<int>(r.y_px) - 30, 61, 61);
            cv::Mat crop;
            cv::resize(img(box & cv::Rect(0, 0, img.cols, img.rows)), crop, cv::Size(), 6, 6, cv::INTER_NEAREST);
            cv::imwrite(std::string(dump) + std::to_string(k++) + ".png", crop);
          }
        }
        for (const Feature& f : found)
          if (std::hypot(f.x - r.x_px, f.y - r.y_px) < 3 * r.sticker_r_px)
            std::printf("   found %.2f %.2f r %.2f res %.3f size %d\n", f.x, f.y, f.r, f.edge_residual, f.size);
        for (const Feature& f : cands)
          if (std::hypot(f.x - r.x_px, f.y - r.y_px) < 1.5 * r.sticker_r_px) std::printf("   cand %.2f %.2f r %.2f\n", f.x, f.y, f.r);
      }
      if (!rr.ok || rr.edge_residual > opt.max_edge_residual_px) ++miss_refine[s]; else ++miss_final[s];
    }
  }
  for (int s = 0; s < 2; ++s) {
    const long missed = miss_candidate[s] + miss_refine[s] + miss_final[s];
    std::printf("  %s: %ld stickers, recall %.5f; misses: no candidate %ld, refinement %ld, later %ld\n", s ? "big" : "small",
                total[s], 1.0 - static_cast<double>(missed) / std::max(1L, total[s]), miss_candidate[s], miss_refine[s], miss_final[s]);
    if (!miss_at[s].empty()) {
      std::printf("    misses by phase (x, y tenths):");
      for (const auto& [k, v] : miss_at[s]) std::printf(" (%d,%d):%d", k.first, k.second, v);
      std::printf("\n");
    }
  }
}

struct Bias {
  int n = 0;
  double sum = 0, sum2 = 0;
  void add(double e) { ++n, sum += e, sum2 += e * e; }
  double mean() const { return n ? sum / n : NAN; }
};

// Radius bias (found - true, px) of the matched stickers of one frame, per size.
// The response the detector is told by radius_bias: the camera's own (srgb for biax's renderer).
Response g_response = Response::srgb;
double g_response_gamma = 2.2;
// Per detect.radius_method, b[2 m + size]: m = 0 class_profile (the default), 1 profile, 2 crossing.
constexpr RadiusMethod kMethods[] = {RadiusMethod::class_profile, RadiusMethod::profile, RadiusMethod::crossing};
void radius_bias(const cv::Mat& img, const std::vector<Feature>& truth, const StickerGeometry& geom, Bias b[6]) {
  for (int m = 0; m < 3; ++m) {
    DetectOptions opt;
    opt.response = g_response;
    opt.response_gamma = g_response_gamma;
    opt.radius_method = kMethods[m];
    auto found = detect_stickers(img, 0, geom, opt);
    for (const Feature& t : truth)
      if (const Feature* f = nearest_feature(found, t.x, t.y, 0.5 * t.r)) b[2 * m + t.size].add(f->r - t.r);
    if (kMethods[m] == RadiusMethod::crossing && std::getenv("BIAX_OC_VERBOSE")) {
      // What the class correction measured on these crossing radii.
      cv::Mat gray;
      sticker_gray(img, gray);
      opt.radius_method = RadiusMethod::class_profile;
      const RadiusCorrection rc = correct_radii(gray, found, opt);
      std::printf("    blur sigma %.3f px; shifts small %+.3f big %+.3f px (fits %d, %d)\n", rc.sigma_px, rc.shift_px[0], rc.shift_px[1],
                  rc.fitted[0], rc.fitted[1]);
    }
  }
}

// The supersampled camera's radius grid: 400 rods of both sizes at the 1600 px scale, sub-pixel
// phases in tenths, stickers of reflectance lo ... hi; with its truth and geometry.
struct RadiusGrid {
  SupersampledGrid spec;
  std::vector<SupersampledRod> rods;
  std::vector<Feature> truth;
  StickerGeometry geometry;
};
RadiusGrid supersampled_radius_grid(double sticker_lo = 0.02, double sticker_hi = 0.06) {
  const double scale = 1600 / 350.0;
  RadiusGrid grid;
  SupersampledGrid& g = grid.spec;
  g.phases = tenths();
  g.small_sticker_r_px = 0.8 * 3 * scale, g.big_sticker_r_px = 0.8 * 5 * scale;
  g.pitch_px = 56, g.nx = g.ny = 20, g.origin_px = 40;
  g.sticker_reflectance_lo = sticker_lo, g.sticker_reflectance_hi = sticker_hi;
  grid.rods = supersampled_grid(g);
  for (const auto& r : grid.rods) grid.truth.push_back(supersampled_truth(r));
  grid.geometry = {g.small_sticker_r_px, g.big_sticker_r_px, scale};
  return grid;
}

// biax's own camera's radius grid: 16 x 16 rods of both sizes at the 2048 px scale in a 1200 px
// frame, rendered with `ro` (then JPEG `jpeg`, 0 none); `truth` and `geometry` receive theirs.
cv::Mat own_radius_grid(const RenderOptions& ro, int jpeg, std::vector<Feature>& truth, StickerGeometry& geometry) {
  std::vector<biax::ParticleState> states;
  long long id = 0;
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 16; ++i) {
      biax::ParticleState st;
      st.particle = id++;
      st.size = (i + j) % 2;
      st.inscribed_radius = st.size ? 0.005 : 0.003;
      st.x = 0.007 + i * 0.0125 + 0.0001 * (id % 7), st.y = 0.007 + j * 0.0125 + 0.00013 * (id % 5);
      st.angle = 0.37 * static_cast<double>(id);
      states.push_back(st);
    }
  biax::camera::CameraModel cam;
  cam.width_px = cam.height_px = 1200;
  cam.top_m = 1200 / cam.px_per_m;
  std::vector<long long> ids;
  for (const auto& st : states) ids.push_back(st.particle);
  const auto looks = draw_looks(ids, ro);
  cv::Mat img = render_frame(states, looks, cam, ro, 0);
  if (jpeg) img = supersampled_jpeg_round_trip(img, jpeg, true);
  std::map<long long, double> first;
  truth.clear();
  for (const auto& row : ground_truth(states, looks, first, cam, ro)) truth.push_back(row.truth.feature);
  const double s = cam.px_per_m / 1000;
  geometry = {ro.sticker_fraction * 3 * s, ro.sticker_fraction * 5 * s, s};
  return img;
}

// The supersampled camera: a grid of both sizes at the 1600 px scale.
void radius_supersampled(double blur, double defocus, double gamma, double sticker_lo, double sticker_hi, int jpeg, bool c420) {
  const RadiusGrid grid = supersampled_radius_grid(sticker_lo, sticker_hi);
  const auto& rods = grid.rods;
  const auto& truth = grid.truth;
  SupersampledCameraOptions o;
  o.width_px = o.height_px = 1200;
  o.blur_sigma_px = blur, o.defocus_radius_px = defocus, o.gamma = gamma, o.jpeg_quality = jpeg, o.chroma_420 = c420;
  Bias b[6];
  g_response = gamma == 1.0 ? Response::linear : Response::gamma;  // the detector told the camera's response
  g_response_gamma = gamma;
  radius_bias(render_supersampled(rods, o), truth, grid.geometry, b);
  g_response = Response::srgb;
  std::printf("  supersampled blur %.1f defocus %.1f gamma %.1f refl %.2f-%.2f jpeg %3d%s | class_profile %+.3f %+.3f | profile %+.3f %+.3f | crossing %+.3f %+.3f (n %d, %d)\n",
              blur, defocus, gamma, sticker_lo, sticker_hi, jpeg, jpeg ? (c420 ? " 420" : " 444") : "    ", b[0].mean(), b[1].mean(), b[2].mean(),
              b[3].mean(), b[4].mean(), b[5].mean(), b[4].n, b[5].n);
}

// biax's own camera (synthetic/render.h) on a grid of rods at the 2048 px scale.
void radius_own(double blur, int sticker_level, int jpeg) {
  RenderOptions ro;
  ro.blur_sigma_px = blur;
  ro.sticker_bgr = cv::Scalar(sticker_level, sticker_level, sticker_level + 2);
  std::vector<Feature> truth;
  StickerGeometry geometry;
  const cv::Mat img = own_radius_grid(ro, jpeg, truth, geometry);
  Bias b[6];
  radius_bias(img, truth, geometry, b);
  std::printf("  own    blur %.1f level %3d                       jpeg %3d     | class_profile %+.3f %+.3f | profile %+.3f %+.3f | crossing %+.3f %+.3f (n %d, %d)\n",
              blur, sticker_level, jpeg, b[0].mean(), b[1].mean(), b[2].mean(), b[3].mean(), b[4].mean(), b[5].mean(), b[4].n, b[5].n);
}

void radius_tables() {
  std::printf("radius bias (found - true, px), mean over matched stickers, small and big, per detect.radius_method\n");
  for (double blur : {0.5, 0.8, 1.2, 1.5}) radius_own(blur, 26, 0);
  for (int level : {10, 60, 100}) radius_own(0.8, level, 0);
  for (int jpeg : {90, 70}) radius_own(0.8, 26, jpeg);
  for (double gamma : {1.0, 2.2})
    for (double blur : {0.5, 0.8, 1.2, 1.5}) radius_supersampled(blur, 0.0, gamma, 0.02, 0.06, 0, true);
  radius_supersampled(0.6, 0.8, 2.2, 0.02, 0.06, 0, true);
  for (double lo : {0.0, 0.1, 0.2}) radius_supersampled(0.8, 0.0, 2.2, lo, lo + 0.02, 0, true);
  for (int jpeg : {90, 70, 50})
    for (bool c : {true, false}) radius_supersampled(0.8, 0.0, 2.2, 0.02, 0.06, jpeg, c);
}


// Issue 29's table: the detector with its DEFAULT options (nothing told about the camera) on the
// three cameras, for camera blurs of sigma 0.5-1.5 px and JPEG 95-70 (0: lossless): radius bias
// (found - true, px) of the small and big stickers, centre RMS (px) and recall.
struct Accuracy {
  Bias radius[2];
  double se_centre = 0;
  long matched = 0, truth = 0;
};
void score_defaults(const cv::Mat& img, const std::vector<Feature>& truth, const StickerGeometry& geom, Accuracy& a) {
  const auto found = detect_stickers(img, 0, geom, DetectOptions{});
  for (const Feature& t : truth) {
    ++a.truth;
    const Feature* f = nearest_feature(found, t.x, t.y, 0.5 * t.r);
    if (!f) continue;
    ++a.matched;
    a.radius[t.size].add(f->r - t.r);
    a.se_centre += (f->x - t.x) * (f->x - t.x) + (f->y - t.y) * (f->y - t.y);
  }
}
void print_defaults(const char* camera, double blur, int jpeg, const Accuracy& a) {
  std::printf("  %-13s blur %.1f jpeg %3d | radius bias small %+.3f big %+.3f px | centre RMS %.4f px | recall %.5f (%ld of %ld)\n", camera,
              blur, jpeg, a.radius[0].mean(), a.radius[1].mean(), a.matched ? std::sqrt(a.se_centre / a.matched) : NAN,
              a.truth ? static_cast<double>(a.matched) / a.truth : NAN, a.matched, a.truth);
}
cv::Mat jpeg_if(const cv::Mat& img, int jpeg) { return jpeg ? supersampled_jpeg_round_trip(img, jpeg, true) : img; }

// The third camera's frames (tests/data/third_camera or the shared data): its own blur (pillbox
// 0.7 + Gaussian 0.39 px, about sigma 0.55) widened to sigma by a Gaussian in linear light (the
// file decoded from sRGB, blurred, encoded again), then JPEG.
void defaults_third(const std::string& dir, double blur, int jpeg) {
  const biax::CsvTable t = biax::read_csv(std::filesystem::path(dir) / "groundtruth.csv");
  std::map<long long, std::vector<Feature>> truth;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t.integer(i, t.column("visible")) != 2) continue;
    Feature f;
    f.x = t.number(i, t.column("x")), f.y = t.number(i, t.column("y")), f.r = t.number(i, t.column("r"));
    f.size = t.rows[i][t.column("size")] == "big" ? 1 : 0;
    truth[t.integer(i, t.column("frame"))].push_back(f);
  }
  constexpr double kOwnSigmaPx = 0.55;
  Accuracy a;
  for (const auto& [frame, rows] : truth) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04lld.png", frame);
    cv::Mat img = cv::imread((std::filesystem::path(dir) / name).string(), cv::IMREAD_COLOR);
    if (img.empty()) continue;
    if (blur > kOwnSigmaPx) {
      cv::Mat lin(img.size(), CV_32FC3);
      img.convertTo(lin, CV_32FC3, 1 / 255.0);
      lin.forEach<cv::Vec3f>([](cv::Vec3f& p, const int*) { for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(biax::srgb_to_linear(p[c])); });
      const double extra = std::sqrt(blur * blur - kOwnSigmaPx * kOwnSigmaPx);
      cv::GaussianBlur(lin, lin, cv::Size(), extra, extra, cv::BORDER_REFLECT);
      lin.forEach<cv::Vec3f>([](cv::Vec3f& p, const int*) { for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(255 * biax::linear_to_srgb(p[c])); });
      lin.convertTo(img, CV_8UC3);
    }
    img = jpeg_if(img, jpeg);
    const StickerGeometry geom = estimate_sticker_geometry({img}, DetectOptions{});
    score_defaults(img, rows, geom, a);
  }
  print_defaults("third camera", std::max(blur, kOwnSigmaPx), jpeg, a);
}

void defaults_table(const std::string& third_dir) {
  std::printf("defaults (detector told nothing; sticker radii estimated where the camera is not ours):\n");
  for (int jpeg : {0, 95, 85, 70})
    for (double blur : {0.5, 1.0, 1.5}) {
      {  // biax's renderer (sRGB-encoded)
        RenderOptions ro;
        ro.blur_sigma_px = blur;
        std::vector<Feature> truth;
        StickerGeometry geometry;
        const cv::Mat img = own_radius_grid(ro, jpeg, truth, geometry);
        Accuracy a;
        score_defaults(img, truth, geometry, a);
        print_defaults("biax render", blur, jpeg, a);
      }
      for (bool srgb : {true, false}) {  // the supersampled camera, sRGB or a pure power 2.2
        const RadiusGrid grid = supersampled_radius_grid();
        SupersampledCameraOptions o;
        o.width_px = o.height_px = 1200;
        o.blur_sigma_px = blur, o.defocus_radius_px = 0;
        o.jpeg_quality = jpeg, o.chroma_420 = true, o.srgb = srgb;
        Accuracy a;
        score_defaults(render_supersampled(grid.rods, o), grid.truth, grid.geometry, a);
        print_defaults(srgb ? "supersampled" : "  (gamma 2.2)", blur, jpeg, a);
      }
      if (!third_dir.empty()) defaults_third(third_dir, blur, jpeg);
    }
}

// r_m at the last frame of a hexagon scenario sequence (scenario.h: shear, persistent rotations,
// 3 % of rods turning 10..25 deg per frame), rendered by either camera, JPEG q with or without
// 4:2:0, tracked by the full tracker (track_frames) and compared with the truth over the rods
// wholly inside the frame. Besides the relative error, its parts: |theta| error on the matched
// pairs, the selection (truth r_m of the tracked rods against all), pairs whose track started
// late (its theta missing the early rotation), and pairs off by >= 90 deg (an unwrap error).
struct RmCase {
  double rel = 0, pair_rel = 0, sel_rel = 0, orient_rms = 0;
  long late = 0, wrapped = 0, big_errors = 0, pairs = 0, truth = 0, nan_last = 0;
};
RmCase rm_case(bool supersampled, int jpeg, bool c420, int frames, int seed, bool verbose) {
  const double scale = (supersampled ? 1600 : 2048) / 350.0;  // px/mm
  const int side = static_cast<int>(std::lround(350 * scale));
  ScenarioOptions so;
  so.corners = 6;
  so.frames = frames;
  so.seed = static_cast<std::uint64_t>(seed);
  const auto all = make_scenario(so);
  std::vector<std::vector<biax::ParticleState>> by_frame(static_cast<std::size_t>(frames));
  for (const auto& s : all) by_frame[static_cast<std::size_t>(s.frame - so.first_frame)].push_back(s);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("biax_rm_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // truth[frame][particle] = (x, y, r, theta deg)
  std::vector<std::map<long long, std::array<double, 4>>> truth(static_cast<std::size_t>(frames));
  std::map<long long, double> first_angle;
  RenderOptions ro;
  ro.jpeg_quality = 0, ro.noise_sigma = 5, ro.flicker = 0.08, ro.seed = static_cast<std::uint64_t>(seed);
  std::vector<long long> ids;
  for (const auto& s : by_frame[0]) ids.push_back(s.particle);
  std::sort(ids.begin(), ids.end());
  const auto looks = draw_looks(ids, ro);
  biax::camera::CameraModel cam;
  cam.width_px = cam.height_px = side;
  cam.px_per_m = scale * 1000, cam.top_m = 0.35;
  for (int k = 0; k < frames; ++k) {
    const auto& st = by_frame[static_cast<std::size_t>(k)];
    cv::Mat img;
    if (supersampled) {
      SupersampledLook look;
      look.seed = static_cast<std::uint64_t>(seed) + 17;
      const auto rods = supersampled_rods_from_states(st, scale * 1000, 0.35, look);
      SupersampledCameraOptions o;
      o.width_px = o.height_px = side;
      o.electrons_at_white = 600;  // sigma ~5 levels
      o.flicker = 0.08;
      o.jpeg_quality = jpeg, o.chroma_420 = c420;
      o.seed = static_cast<std::uint64_t>(seed) + 3;
      env_optics(o);
      img = render_supersampled(rods, o, k);
      for (std::size_t i = 0; i < rods.size(); ++i) {
        const auto& s = st[i];
        if (!k) first_angle[s.particle] = s.angle;
        truth[static_cast<std::size_t>(k)][s.particle] = {rods[i].x_px, rods[i].y_px, rods[i].sticker_r_px,
                                                          (s.angle - first_angle[s.particle]) * 180 / M_PI};
      }
    } else {
      img = render_frame(st, looks, cam, ro, k);
      if (jpeg) img = supersampled_jpeg_round_trip(img, jpeg, c420);
      for (const auto& row : ground_truth(st, looks, first_angle, cam, ro))
        truth[static_cast<std::size_t>(k)][row.truth.particle] = {row.truth.feature.x, row.truth.feature.y, row.truth.feature.r,
                                                                 row.truth.theta};
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%04d.png", k);
    cv::imwrite((dir / name).string(), img);
  }
  TrackOptions opt;
  opt.px_per_mm = scale;
  opt.small_sticker_diameter_mm = 0.8 * 6, opt.big_sticker_diameter_mm = 0.8 * 10;
  opt.write_overlays = false;
  if (supersampled) opt.detect.response = Response::gamma, opt.detect.response_gamma = 2.2;
  if (const char* e = std::getenv("BIAX_RM_MINCONF")) opt.dots.min_confidence = std::atof(e);
  if (const char* e = std::getenv("BIAX_RM_MINPEAK")) opt.dots.min_peak_chroma = std::atof(e);
  if (const char* e = std::getenv("BIAX_RM_LUMA")) opt.dots.luma_centroid = std::atoi(e) != 0;
  FrameSource src(dir.string());
  const TrackResult res = track_frames(src, opt);
  std::filesystem::remove_all(dir);
  // Each track's first frame with a finite theta.
  std::map<long long, long long> start;
  for (const auto& t : res.trajectories)
    if (std::isfinite(t.theta)) {
      auto it = start.find(t.particle);
      if (it == start.end() || t.feature.frame < it->second) start[t.particle] = t.feature.frame;
    }
  auto inside = [&](const std::array<double, 4>& t) {
    return t[0] - t[2] > 2 && t[1] - t[2] > 2 && t[0] + t[2] < side - 3 && t[1] + t[2] < side - 3;
  };
  RmCase c;
  const auto& last = truth.back();
  double s_truth = 0, s_tr = 0, s_pair_tr = 0, s_pair_truth = 0, se = 0;
  long n_tr = 0, n_angle = 0;
  for (const auto& [id, t] : last)
    if (inside(t)) s_truth += std::abs(t[3]), ++c.truth;
  // Nearest truth by a coarse grid.
  const double cell = 20;
  const int gn = static_cast<int>(side / cell) + 1;
  std::vector<std::vector<long long>> grid(static_cast<std::size_t>(gn * gn));
  for (const auto& [id, t] : last) {
    const int gx = std::clamp(static_cast<int>(t[0] / cell), 0, gn - 1), gy = std::clamp(static_cast<int>(t[1] / cell), 0, gn - 1);
    grid[static_cast<std::size_t>(gy * gn + gx)].push_back(id);
  }
  const long long last_frame = frames - 1;
  for (const auto& row : res.trajectories) {
    if (row.feature.frame != last_frame) continue;
    const int gx = static_cast<int>(row.feature.x / cell), gy = static_cast<int>(row.feature.y / cell);
    long long best = -1;
    double bd = 1e9;
    for (int j = gy - 1; j <= gy + 1; ++j)
      for (int i = gx - 1; i <= gx + 1; ++i) {
        if (i < 0 || j < 0 || i >= gn || j >= gn) continue;
        for (long long id : grid[static_cast<std::size_t>(j * gn + i)]) {
          const auto& t = last.at(id);
          const double d = std::hypot(t[0] - row.feature.x, t[1] - row.feature.y);
          if (d < bd) bd = d, best = id;
        }
      }
    if (best < 0 || bd > 0.5 * last.at(best)[2] || !inside(last.at(best))) continue;
    const auto& t = last.at(best);
    if (!std::isfinite(row.theta)) {
      ++c.nan_last;
      continue;
    }
    s_tr += std::abs(row.theta), ++n_tr;
    s_pair_tr += std::abs(row.theta), s_pair_truth += std::abs(t[3]), ++c.pairs;
    const double e = row.theta - t[3];
    se += e * e, ++n_angle;
    if (std::abs(e) >= 90) ++c.wrapped;
    if (std::abs(e) >= 10) ++c.big_errors;
    if (start[row.particle] > 0) ++c.late;
    if (verbose && (std::abs(e) > 3 || start[row.particle] > 0))
      std::printf("    rod %lld at %.1f %.1f size %d: theta %.2f truth %.2f (start %lld)\n", best, t[0], t[1], row.feature.size, row.theta, t[3],
                  start[row.particle]);
  }
  const double rm_truth = s_truth / c.truth, rm_tr = s_tr / n_tr;
  c.rel = (rm_tr - rm_truth) / rm_truth;
  c.pair_rel = (s_pair_tr - s_pair_truth) / s_pair_truth;
  c.sel_rel = (s_pair_truth / c.pairs - rm_truth) / rm_truth;
  c.orient_rms = std::sqrt(se / std::max(1L, n_angle));
  return c;
}

void rm_table(int frames, const std::vector<int>& seeds) {
  std::printf("r_m at the last frame (%d frames, hexagons, flicker 0.08, noise ~5 levels), relative error %%; parts: pairs = "
              "|theta| error on matched rods, sel = truth r_m of the tracked rods vs all; late = tracks starting after frame 0, wrap = "
              "|theta error| >= 90 deg, nan = matched without theta\n", frames);
  const bool verbose = std::getenv("BIAX_RM_VERBOSE") != nullptr;
  for (bool supersampled : {false, true})
    for (int jpeg : {0, 95, 85, 70, 50})
      for (bool c420 : {true, false}) {
        if (!jpeg && !c420) continue;
        if (const char* only = std::getenv("BIAX_RM_ONLY"); only && std::atoi(only) != jpeg) continue;
        if (const char* cam = std::getenv("BIAX_RM_CAMERA"); cam && std::string(cam) != (supersampled ? "supersampled" : "own")) continue;
        if (const char* ch = std::getenv("BIAX_RM_CHROMA"); ch && std::atoi(ch) != (c420 ? 420 : 444)) continue;
        RmCase sum;
        for (int seed : seeds) {
          const RmCase c = rm_case(supersampled, jpeg, c420, frames, seed, verbose);
          sum.rel += c.rel / seeds.size(), sum.pair_rel += c.pair_rel / seeds.size(), sum.sel_rel += c.sel_rel / seeds.size();
          sum.orient_rms += c.orient_rms / seeds.size();
          sum.late += c.late, sum.wrapped += c.wrapped, sum.big_errors += c.big_errors, sum.pairs += c.pairs, sum.truth += c.truth, sum.nan_last += c.nan_last;
        }
        std::printf("  %-5s jpeg %3d%s | r_m %+7.3f %%  (pairs %+7.3f %%, sel %+7.3f %%)  theta RMS %.3f deg | >10 deg %ld late %ld wrap %ld nan %ld of %ld\n",
                    supersampled ? "supersampled" : "own", jpeg, jpeg ? (c420 ? " 420" : " 444") : "    ", 100 * sum.rel, 100 * sum.pair_rel,
                    100 * sum.sel_rel, sum.orient_rms, sum.big_errors, sum.late, sum.wrapped, sum.nan_last, sum.truth);
        std::fflush(stdout);
      }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "phase1") phases(std::atof(argv[2]), std::atoi(argv[3]), std::atoi(argv[4]), std::atoi(argv[5]));
  if (what == "phases" || what == "all") {
    phases(1600 / 350.0, 0, 0, 4);
    phases(1600 / 350.0, 6, 0, 4);
    phases(1600 / 350.0, 6, 70, 4);
    phases(2048 / 350.0, 0, 0, 2);
  }
  if (what == "radius" || what == "all") radius_tables();
  // defaults [third camera dir]: the radius bias, centre RMS and recall with the detector's defaults.
  if (what == "defaults") defaults_table(argc > 2 ? argv[2] : "");
  // One case of the radius table: supersampled BLUR GAMMA JPEG [DEFOCUS] or own BLUR LEVEL JPEG.
  if (what == "radius1" && argc > 5 && std::string(argv[2]) == "supersampled")
    radius_supersampled(std::atof(argv[3]), argc > 6 ? std::atof(argv[6]) : 0.0, std::atof(argv[4]), 0.02, 0.06, std::atoi(argv[5]), true);
  if (what == "radius1" && argc > 5 && std::string(argv[2]) == "own") radius_own(std::atof(argv[3]), std::atoi(argv[4]), std::atoi(argv[5]));
  if (what == "rm" || what == "all") {
    const int frames = argc > 2 ? std::atoi(argv[2]) : 10;
    std::vector<int> seeds{21};
    if (argc > 3) seeds.assign(1, std::atoi(argv[3]));
    rm_table(frames, seeds);
  }
  return 0;
}
