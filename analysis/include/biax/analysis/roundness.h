#pragma once
// Wadell roundness of a particle from a binary image (docs/physics.md, Definitions: R = mean
// radius of curvature of the corners / radius of the largest inscribed circle, on a 2D image of
// the particle at 600 dpi),
// by computational geometry after Zheng & Hryciw (2015, Geotechnique 65(6)). The defaults follow
// their MATLAB code (File Exchange 60651: discrete_boundary, nonparametric_fitting,
// segment_boundary, concave_convex, compute_corner_circles / fit_small_circles; defaults span
// 0.07, tol 0.3, factor 0.98, 3 points) step by step:
//   1. Boundary: the particle's outer boundary pixels (8-connected trace, pixel centres), from the
//      leftmost boundary pixel in the row of the rounded centroid, counterclockwise on screen, the
//      first pixel repeated at the end; in polar form about the rounded centroid, the angle phi
//      measured from the west (0 at the first pixel, 2 pi at the repeated one).
//   2. Smoothing: rho(phi) by MATLAB's smooth(phi, rho, span, 'loess'): for each point the
//      ceil(span n) points nearest in phi (ties included), tricube weights over the farthest of
//      them, a weighted local QUADRATIC fit evaluated at the point. The data are not periodic:
//      near phi = 0 and 2 pi (the west point) the span is one-sided. Back to x, y; the last point
//      set to the first. Where it matters: a local linear fit ('lowess', the simplified set's choice)
//      cuts a corner's peak (on the 5-gon's vertex 5.4 px against 2.6 px), and the corner
//      circles grow with it; the quadratic reproduces any quadratic rho(phi) exactly.
//   3. Key points: Kovesi's lineseg on the smoothed closed boundary: from the current point, the
//      chord to the last point is shortened to its point of largest deviation (distance from the
//      chord's line) until no point deviates by more than the tolerance; that end is a key point
//      and the next chord starts there. Not Douglas-Peucker: the split points differ.
//   4. Convex / concave: a key point is convex when it lies farther from the inscribed circle's
//      centre than the intersection of the ray through it with the chord of its two neighbours.
//   5. Corner circles, along the convex key points in boundary order (fit_small_circles): from
//      the first point fp and the last lp, a geometric least-squares circle (Gauss-Newton from
//      the algebraic fit) through points fp..lp (at least 4: lp >= fp + 3); it is kept when its
//      centre's pixel is a particle pixel, its radius is below the inscribed radius, and no
//      smoothed boundary point is nearer its centre than factor x radius (the boundary may
//      enter the circle by 2 %; the test is against the whole smoothed boundary, not the key
//      points); else lp steps back, and at 4 points fp steps on. After a circle the next starts
//      after its last point. Then the wrap (compute_corner_circles): the points left over at
//      both ends are fitted as one run, or, when the first circle starts at one of the first two
//      points and the last ends at one of the last two, those two circles are refitted as one
//      run (a corner at the west point is not cut in two).
//   6. R = mean corner radius / inscribed radius, the inscribed radius being the largest
//      Euclidean distance transform value (a pixel centre to the nearest background pixel
//      centre, MATLAB's bwdist), capped at 1.
// Where the original's choices matter, simpler alternatives stay selectable (RoundnessOptions;
// RoundnessOptions::simplified() sets them all). The reference values R 0.17-0.26 for 5-7
// corners (docs/guide/study.md, the table's reference column) are the wadell_rs port's loess,
// which fits the windows unweighted: that one step
// (LoessWeights::uniform) takes biax from 0.130-0.182 to 0.188-0.259; RoundnessOptions::wadell_rs()
// sets the port's steps (docs/guide/study.md: the side-by-side table, bench/roundness/compare_peer.sh). Not reproduced: the original converts the polar
// boundary back about the unrounded centroid (a shift of up to 0.7 px against the image); biax
// uses the rounded centroid both ways. biax fills holes and refuses particles that touch the
// image edge or are not star-shaped about the centroid (rho(phi) must be a function).
// A disk gives R ~ 1; sharp corners give small R, set by the pixels and the smoothing. R is a
// property of the image as much as of the shape: compare particles imaged alike
// (docs/physics.md, Definitions, fixes 600 dpi; `polygon_image` draws a regular polygon so).
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/choice.h"
#include "biax/common/particle_state.h"

namespace biax::analysis {

// Each step's variant; the first of each is Zheng & Hryciw's.
enum class Loess { quadratic, linear };             // local fit degree: MATLAB 'loess' / 'lowess' (simplified)
enum class LoessWindow { nearest, periodic };       // span points nearest in phi, one-sided at the ends / wrapped (simplified)
enum class LoessWeights { tricube, uniform };       // MATLAB's smooth / none (the wadell_rs port's loess, an ordinary least-squares fit)
enum class Segmentation { kovesi, douglas_peucker };  // key points: lineseg / recursive split (simplified)
enum class Convexity { centre_ray, turn };          // convex by the ray from the inscribed centre / by the turn's sign (simplified)
enum class CircleTest { boundary, boundary_tolerance, key_points };
// boundary: no smoothed boundary point nearer the centre than factor x r (original);
// boundary_tolerance: ... than r - ((1 - factor) r + line tolerance) (simplified);
// key_points: no key point nearer than factor x r (the wadell_rs port's reading).
enum class CircleFit { geometric, algebraic };       // Gauss-Newton on the distances / Kasa (simplified)
enum class CornerSearch { zheng, greedy };
// zheng: fit_small_circles and the wrap pass above, >= 4 points, centre on a particle pixel;
// greedy (simplified): the convex points from a concave key point on, the longest run of >= 3
// from each start whose centre is nearer the inscribed centre than the run's points are, no wrap.
enum class InscribedRadius { pixel_centres, pixel_edges };  // bwdist max / max - 0.5 px (simplified)

// Each variant's names (the CLI's flags, summary.json, set_roundness_option), one table per enum.
inline constexpr ChoiceName<Loess> kLoessNames[] = {{Loess::quadratic, "quadratic"}, {Loess::linear, "linear"}};
inline constexpr ChoiceName<LoessWindow> kLoessWindowNames[] = {{LoessWindow::nearest, "nearest"},
                                                                {LoessWindow::periodic, "periodic"}};
inline constexpr ChoiceName<LoessWeights> kLoessWeightsNames[] = {{LoessWeights::tricube, "tricube"},
                                                                  {LoessWeights::uniform, "uniform"}};
inline constexpr ChoiceName<Segmentation> kSegmentationNames[] = {{Segmentation::kovesi, "kovesi"},
                                                                  {Segmentation::douglas_peucker, "douglas_peucker"}};
inline constexpr ChoiceName<Convexity> kConvexityNames[] = {{Convexity::centre_ray, "centre_ray"}, {Convexity::turn, "turn"}};
inline constexpr ChoiceName<CircleTest> kCircleTestNames[] = {{CircleTest::boundary, "boundary"},
                                                              {CircleTest::boundary_tolerance, "boundary_tolerance"},
                                                              {CircleTest::key_points, "key_points"}};
inline constexpr ChoiceName<CircleFit> kCircleFitNames[] = {{CircleFit::geometric, "geometric"},
                                                            {CircleFit::algebraic, "algebraic"}};
inline constexpr ChoiceName<CornerSearch> kCornerSearchNames[] = {{CornerSearch::zheng, "zheng"},
                                                                  {CornerSearch::greedy, "greedy"}};
inline constexpr ChoiceName<InscribedRadius> kInscribedRadiusNames[] = {{InscribedRadius::pixel_centres, "pixel_centres"},
                                                                        {InscribedRadius::pixel_edges, "pixel_edges"}};
constexpr std::span<const ChoiceName<Loess>> choice_names(Loess) { return kLoessNames; }
constexpr std::span<const ChoiceName<LoessWindow>> choice_names(LoessWindow) { return kLoessWindowNames; }
constexpr std::span<const ChoiceName<LoessWeights>> choice_names(LoessWeights) { return kLoessWeightsNames; }
constexpr std::span<const ChoiceName<Segmentation>> choice_names(Segmentation) { return kSegmentationNames; }
constexpr std::span<const ChoiceName<Convexity>> choice_names(Convexity) { return kConvexityNames; }
constexpr std::span<const ChoiceName<CircleTest>> choice_names(CircleTest) { return kCircleTestNames; }
constexpr std::span<const ChoiceName<CircleFit>> choice_names(CircleFit) { return kCircleFitNames; }
constexpr std::span<const ChoiceName<CornerSearch>> choice_names(CornerSearch) { return kCornerSearchNames; }
constexpr std::span<const ChoiceName<InscribedRadius>> choice_names(InscribedRadius) { return kInscribedRadiusNames; }

struct RoundnessOptions {
  double loess_span = 0.07;         // fraction of the boundary points in each local fit (Zheng & Hryciw's default)
  double line_tolerance_px = 0.3;   // largest distance of the boundary from its straight segments
  double circle_factor = 0.98;      // a corner circle may hold no boundary point closer than this x its radius
  Loess smoothing = Loess::quadratic;
  LoessWindow loess_window = LoessWindow::nearest;
  LoessWeights loess_weights = LoessWeights::tricube;
  Segmentation segmentation = Segmentation::kovesi;
  Convexity convexity = Convexity::centre_ray;
  CircleTest circle_test = CircleTest::boundary;
  CircleFit circle_fit = CircleFit::geometric;
  CornerSearch corner_search = CornerSearch::zheng;
  InscribedRadius inscribed = InscribedRadius::pixel_centres;

  // The simpler alternative of every step: a local linear fit over a periodic window,
  // Douglas-Peucker key points, the turn's sign, the boundary test with the line tolerance, the
  // algebraic (Kasa) fit, the greedy search and the inscribed radius to the pixel edges (R 0.25,
  // 0.30, 0.35, 0.87 for 5, 6, 7, 11 corners).
  static RoundnessOptions simplified();
  // The steps of the wadell_rs port (PaPieta/wadell_rs, smoothing_method="loess") where they
  // depart from the original: unweighted local quadratics, the turn's sign, the greedy search with
  // >= 3 points, the key-point test, the algebraic (Coope) fit. Its window (the +-ceil(span n / 2)
  // neighbours in trace order, clipped at the trace's start) and its trace's start (the top-left
  // pixel) are not reproduced. R 0.19, 0.22, 0.26, 0.44 for 5, 6, 7, 11 corners (the port: 0.18,
  // 0.22, 0.26, 0.44 on the same rasters; docs/guide/study.md).
  static RoundnessOptions wadell_rs();

  // Throws biax::Error "<source>: <field>: expected ..." naming the first bad field.
  void validate(const std::string& source = "options") const;
};

// Sets the variant `key` (smoothing, loess_window, loess_weights, segmentation, convexity, circle_test,
// circle_fit, corner_search, inscribed) to the variant named `value` (e.g. "quadratic");
// throws biax::Error "<source>: roundness.<key>: expected one of ..." otherwise.
void set_roundness_option(RoundnessOptions& options, const std::string& key, const std::string& value,
                          const std::string& source = "options");
// Every variant key with the name of its current value, in the order above.
std::vector<std::pair<std::string, std::string>> roundness_option_names(const RoundnessOptions& options);
// The names a variant key takes, the original's first (empty for an unknown key).
std::vector<std::string> roundness_option_choices(const std::string& key);

struct CornerCircle {
  double x = 0, y = 0, r = 0;  // px, image convention
};

struct RoundnessResult {
  double roundness = 0;               // mean corner radius / inscribed radius (at most 1)
  double inscribed_radius_px = 0;     // largest inscribed circle
  double inscribed_x = 0, inscribed_y = 0;
  double mean_corner_radius_px = 0;
  std::vector<CornerCircle> corners;
  std::vector<Point2> boundary;       // smoothed, px, closed (the first point repeated last)
  std::vector<Point2> key_points;     // px, without the repeated last
  int convex_key_points = 0;
};

// The largest connected component of `binary` (8-bit, particle non-zero), its holes filled.
// Throws biax::Error when the image holds no particle, one too small to have corners, one that
// touches the image edge, or one not star-shaped about its centroid (the boundary is smoothed
// as a radius against the angle).
RoundnessResult wadell_roundness(const cv::Mat& binary, const RoundnessOptions& options = {});

// A binary image (particle 255) of a regular polygon of `corners` sides (0: a disk) with the
// given inscribed diameter in pixels, a face normal at `angle_rad`, and a margin of empty pixels.
// Sub-pixel vertex positions (fillPoly with fractional bits), no anti-aliasing: a binary image.
cv::Mat polygon_image(int corners, double inscribed_diameter_px, double angle_rad = 0.0, int margin_px = 8);

// R of a regular polygon (0: disk) drawn at `orientations` angles evenly spread over its
// symmetry angle: many corners leave R sensitive to how the shape sits on the pixel grid, as
// particles imaged at random orientations would; their mean is the shape's R.
struct PolygonRoundness {
  double mean = 0, sd = 0, min = 0, max = 0;
  std::vector<double> values;  // per orientation
  RoundnessResult first;       // at angle 0 (for a check image)
  cv::Mat first_image;
};
PolygonRoundness polygon_roundness(int corners, double inscribed_diameter_px, int orientations,
                                   const RoundnessOptions& options = {});

// R of a regular polygon over several resolutions and its orientations at each: how much the
// raster moves it. The corners of a many-cornered polygon span a few pixels at 600 dpi, so its R
// changes with the dpi by far more than its orientation scatter (13 corners: 0.89 at 600 dpi,
// 0.48 at 1200); the study reports the spread beside R and fits with it. A resolution at which
// the shape cannot be measured (no corner circle fits on too few pixels) is listed, not fatal.
struct RoundnessSpread {
  std::vector<double> dpi;                 // the resolutions asked for
  std::vector<PolygonRoundness> at;        // per resolution; values empty where it failed
  std::vector<std::string> failures;       // "300 dpi: <why>"
  double mean = 0, sd = 0, min = 0, max = 0;  // over every orientation at every resolution measured
  int measurements = 0;
};
RoundnessSpread polygon_roundness_spread(int corners, double inscribed_diameter_mm, const std::vector<double>& dpis,
                                         int orientations, const RoundnessOptions& options = {});

// The particle in grey with its smoothed boundary, the largest inscribed circle (blue) and the
// corner circles (red), to check what was measured.
cv::Mat draw_roundness(const cv::Mat& binary, const RoundnessResult& result);

}  // namespace biax::analysis
