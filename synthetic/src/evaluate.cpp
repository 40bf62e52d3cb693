#include "biax/synthetic/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "biax/common/error.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/tracking/features.h"

namespace biax::synthetic {

using tracking::Feature;
using tracking::kNaN;
namespace {

struct Row {
  long long frame = 0;
  double x = 0, y = 0, r = kNaN, angle = kNaN, theta = kNaN;
  double x_mm = kNaN, y_mm = kNaN;  // a calibrated camera's (or the truth's) box-frame position
  int size = -1;
  long long particle = -1;
  double border_px = 1e9;  // truth only: sticker edge to image border (ground_truth.h GroundTruthRow)
};

std::vector<Row> load(const CsvTable& t) {
  const std::size_t cf = t.column("frame"), cx = t.column("x"), cy = t.column("y");
  const auto cr = t.find_column("r"), ca = t.find_column("angle"), ct = t.find_column("theta"),
             cs = t.find_column("size"), cp = t.find_column("particle"), cb = t.find_column("border_px"),
             cxm = t.find_column("x_mm"), cym = t.find_column("y_mm"), cv = t.find_column("visible");
  auto num = [&](std::size_t i, std::optional<std::size_t> c) {
    if (!c) return kNaN;
    const std::string& s = t.rows[i][*c];
    if (s.empty() || s == "nan" || s == "NaN" || s == "-nan") return kNaN;
    return t.number(i, *c);
  };
  std::vector<Row> rows(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    Row& r = rows[i];
    r.frame = t.integer(i, cf);
    r.x = t.number(i, cx);
    r.y = t.number(i, cy);
    // The same rule as every reader of these columns (feature_io, link): a row without a finite
    // position is an error, not a row to drop.
    if (!std::isfinite(r.x) || !std::isfinite(r.y))
      throw Error(t.source + ":" + std::to_string(t.line_numbers[i]) + ": columns x, y: expected finite numbers");
    r.r = num(i, cr);
    if (cr && !(std::isnan(r.r) || (r.r > 0 && std::isfinite(r.r))))
      throw Error(t.source + ":" + std::to_string(t.line_numbers[i]) + ": column 'r': expected a positive radius (px), got " +
                  t.rows[i][*cr]);
    r.angle = num(i, ca);
    r.theta = num(i, ct);
    r.x_mm = num(i, cxm);
    r.y_mm = num(i, cym);
    // Other generators' truth tables name the size class ("small" / "big") and flag stickers cut by
    // the image border with visible = 1 (2 = fully inside) instead of biax's border_px.
    if (cs) {
      const std::string& s = t.rows[i][*cs];
      r.size = s == "small" ? 0 : s == "big" ? 1 : static_cast<int>(t.integer(i, *cs));
    }
    if (cp) r.particle = t.integer(i, *cp);
    if (cb) r.border_px = t.number(i, *cb);
    else if (cv && t.integer(i, *cv) < 2) r.border_px = -1;
  }
  return rows;
}

double wrap_deg(double a) {
  a = std::remainder(a, 360.0);
  return a <= -180.0 ? a + 360.0 : a;
}

struct Rotation {
  double rm = kNaN, ratio = kNaN;
};
Rotation rotations_at(const std::vector<Row>& rows, long long frame) {
  double s_all = 0, s_small = 0, s_big = 0;
  long long n_all = 0, n_small = 0, n_big = 0;
  for (const Row& r : rows) {
    if (r.frame != frame || !std::isfinite(r.theta) || r.border_px < 0) continue;
    const double a = std::abs(r.theta);
    s_all += a, ++n_all;
    if (r.size == 0) s_small += a, ++n_small;
    if (r.size == 1) s_big += a, ++n_big;
  }
  Rotation out;
  if (n_all) out.rm = s_all / n_all;
  if (n_small && n_big && s_big > 0) out.ratio = (s_small / n_small) / (s_big / n_big);
  return out;
}

// The truth is a render's groundtruth.csv: ids and cumulative rotations. A feature table in its
// place would give identity switches -1 and NaN rotations with exit 0.
void check_truth_columns(const CsvTable& truth_table) {
  for (const char* column : {"particle", "theta"})
    if (!truth_table.has_column(column))
      throw Error(truth_table.source + ": column '" + column + "': expected a groundtruth.csv of biax render (frame, particle, x, y, r, size, angle, theta)");
}

// The option's match radius, or half the smallest sticker radius of the truth.
double match_radius(const EvaluateOptions& options, const std::vector<Row>& truth, const CsvTable& truth_table) {
  double match_r = options.match_radius_px;
  if (match_r <= 0) {
    double r_min = 1e300;
    for (const Row& t : truth)
      if (std::isfinite(t.r)) r_min = std::min(r_min, t.r);
    if (r_min == 1e300) throw Error(truth_table.source + ": column 'r': expected sticker radii (or give a match radius)");
    match_r = 0.5 * r_min;
  }
  return match_r;
}

using RowsByFrame = std::map<long long, std::vector<std::size_t>>;
RowsByFrame rows_by_frame(const std::vector<Row>& rows) {
  RowsByFrame out;
  for (std::size_t i = 0; i < rows.size(); ++i) out[rows[i].frame].push_back(i);
  return out;
}

// Tables of two different sequences (or a truth for other frames) share no frame: every truth
// sticker would count as missed, recall 0, exit 0. Refused, naming both ranges.
void require_common_frames(const RowsByFrame& tracked_by_frame, const RowsByFrame& truth_by_frame,
                           const CsvTable& tracked_table, const CsvTable& truth_table) {
  if (!tracked_by_frame.empty() && !truth_by_frame.empty() &&
      std::none_of(tracked_by_frame.begin(), tracked_by_frame.end(),
                   [&](const auto& f) { return truth_by_frame.count(f.first) > 0; }))
    throw Error(tracked_table.source + ": column 'frame': expected frames in common with " + truth_table.source +
                ", got frames " + std::to_string(tracked_by_frame.begin()->first) + "-" +
                std::to_string(tracked_by_frame.rbegin()->first) + " against the truth's " +
                std::to_string(truth_by_frame.begin()->first) + "-" + std::to_string(truth_by_frame.rbegin()->first));
}

// Which scores both tables have the columns for.
struct Scored {
  bool r, size, angle, ids, theta, mm;
};
Scored scored_columns(const CsvTable& tracked_table, const CsvTable& truth_table) {
  Scored s;
  s.r = tracked_table.has_column("r");
  s.size = tracked_table.has_column("size") && truth_table.has_column("size");
  s.angle = tracked_table.has_column("angle") && truth_table.has_column("angle");
  s.ids = tracked_table.has_column("particle") && truth_table.has_column("particle");
  s.theta = tracked_table.has_column("theta") && truth_table.has_column("theta");
  s.mm = tracked_table.has_column("x_mm") && tracked_table.has_column("y_mm") && truth_table.has_column("x_mm") &&
         truth_table.has_column("y_mm");
  return s;
}

struct Pair {
  double d2;
  std::size_t f, t;  // tracked row, truth row
};

// One frame's matching: tracked and truth rows within match_r of each other, nearest pairs
// first, each row in one pair at most.
std::vector<Pair> match_frame(const std::vector<Row>& tracked, const std::vector<Row>& truth,
                              const std::vector<std::size_t>& fids, const std::vector<std::size_t>& tids, double match_r) {
  // Grid of truth stickers with cell = match radius: candidates lie in the 3x3 neighbourhood.
  std::unordered_map<long long, std::vector<std::size_t>> grid;
  // Cells of match_r; the index is clamped in double before the cast (fuzzing: x = 1.9e62 made
  // it overflow). Rows beyond 2^30 cells share the edge cell, which only adds candidates.
  auto cell = [&](double v) {
    return static_cast<long long>(std::clamp(std::floor(v / match_r), -1073741824.0, 1073741823.0)) + (1LL << 30);
  };
  auto key = [&](double x, double y) { return static_cast<long long>((static_cast<unsigned long long>(cell(y)) << 32) | static_cast<unsigned long long>(cell(x))); };
  for (std::size_t t : tids) grid[key(truth[t].x, truth[t].y)].push_back(t);
  std::vector<Pair> pairs;
  for (std::size_t f : fids) {
    const Row& a = tracked[f];
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        auto g = grid.find(key(a.x + dx * match_r, a.y + dy * match_r));
        if (g == grid.end()) continue;
        for (std::size_t t : g->second) {
          const double d2 = (a.x - truth[t].x) * (a.x - truth[t].x) + (a.y - truth[t].y) * (a.y - truth[t].y);
          if (d2 <= match_r * match_r) pairs.push_back({d2, f, t});
        }
      }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
  std::vector<Pair> matched;
  std::unordered_map<std::size_t, char> used_f, used_t;
  for (const Pair& p : pairs) {
    if (used_f.count(p.f) || used_t.count(p.t)) continue;
    used_f[p.f] = 1, used_t[p.t] = 1;
    matched.push_back(p);
  }
  return matched;
}

// (frame, other table's id) per id, for identity changes.
using IdsOverFrames = std::map<long long, std::vector<std::pair<long long, long long>>>;

// The sums over the matched pairs of required truth stickers.
struct MatchSums {
  double se_mm = 0, max_mm = 0;
  long long n_mm = 0;
  double se_c = 0, se_r = 0, sum_r = 0, se_a = 0, se_t = 0;
  long long n_r = 0, size_ok = 0, n_truth_angle = 0, n_theta = 0;
  std::vector<double> angle_errors;
  IdsOverFrames by_track, by_truth;  // track id -> truth ids, truth id -> track ids

  void add(const Row& a, const Row& b, double d2, long long frame, const Scored& have, EvaluateReport& rep) {
    ++rep.matched;
    se_c += d2;
    rep.centre_max_px = std::max(rep.centre_max_px, std::sqrt(d2));
    if (have.r && std::isfinite(a.r) && std::isfinite(b.r)) se_r += (a.r - b.r) * (a.r - b.r), sum_r += a.r - b.r, ++n_r;
    if (have.size && a.size == b.size) ++size_ok;
    if (have.mm && std::isfinite(a.x_mm) && std::isfinite(b.x_mm)) {
      const double e2 = (a.x_mm - b.x_mm) * (a.x_mm - b.x_mm) + (a.y_mm - b.y_mm) * (a.y_mm - b.y_mm);
      se_mm += e2, ++n_mm, max_mm = std::max(max_mm, std::sqrt(e2));
    }
    if (have.angle && std::isfinite(b.angle)) {
      ++n_truth_angle;
      if (std::isfinite(a.angle)) {
        const double e = wrap_deg(a.angle - b.angle);
        se_a += e * e;
        angle_errors.push_back(std::abs(e));
      }
    }
    if (have.theta && std::isfinite(a.theta) && std::isfinite(b.theta)) se_t += (a.theta - b.theta) * (a.theta - b.theta), ++n_theta;
    if (have.ids) {
      by_track[a.particle].push_back({frame, b.particle});
      by_truth[b.particle].push_back({frame, a.particle});
    }
  }
};

// Recall, precision and the error metrics from the sums.
void metrics_into(MatchSums& s, long long matched_optional, const Scored& have, EvaluateReport& rep) {
  rep.recall = rep.truth_features ? static_cast<double>(rep.matched) / rep.truth_features : kNaN;
  rep.optional_matched = matched_optional;
  rep.precision = rep.tracked_features > matched_optional
                      ? static_cast<double>(rep.matched) / (rep.tracked_features - matched_optional) : kNaN;
  rep.centre_rms_px = rep.matched ? std::sqrt(s.se_c / rep.matched) : kNaN;
  if (s.n_r) rep.radius_rms_px = std::sqrt(s.se_r / s.n_r), rep.radius_bias_px = s.sum_r / s.n_r;
  if (have.size && rep.matched) rep.size_accuracy = static_cast<double>(s.size_ok) / rep.matched;
  std::vector<double>& angle_errors = s.angle_errors;
  rep.angle_pairs = static_cast<long long>(angle_errors.size());
  if (s.n_truth_angle) rep.angle_coverage = static_cast<double>(rep.angle_pairs) / s.n_truth_angle;
  if (!angle_errors.empty()) {
    rep.orientation_rms_deg = std::sqrt(s.se_a / angle_errors.size());
    std::sort(angle_errors.begin(), angle_errors.end());
    rep.orientation_max_deg = angle_errors.back();
    rep.orientation_p99_deg = angle_errors[static_cast<std::size_t>(0.99 * (angle_errors.size() - 1))];
    rep.orientation_outliers = std::count_if(angle_errors.begin(), angle_errors.end(), [](double e) { return e > 10.0; });
  }
  if (s.n_theta) rep.theta_rms_deg = std::sqrt(s.se_t / s.n_theta);
  if (s.n_mm) rep.position_rms_mm = std::sqrt(s.se_mm / s.n_mm), rep.position_max_mm = s.max_mm;
}

// Changes of the other table's id along each id's frames.
long long identity_changes(IdsOverFrames& m) {
  long long n = 0;
  for (auto& [id, seq] : m) {
    std::sort(seq.begin(), seq.end());
    for (std::size_t i = 1; i < seq.size(); ++i)
      if (seq[i].second != seq[i - 1].second) ++n;
  }
  return n;
}

// r_m at the truth's last frame, or, if the tracks miss it, at the last frame both tables have
// (a missing frame is not a missing theta column).
void last_frame_rotations_into(const std::vector<Row>& tracked, const std::vector<Row>& truth,
                               const RowsByFrame& tracked_by_frame, const RowsByFrame& truth_by_frame, bool have_theta,
                               EvaluateReport& rep) {
  rep.last_frame = truth_by_frame.rbegin()->first;
  for (auto f = truth_by_frame.rbegin(); f != truth_by_frame.rend(); ++f)
    if (tracked_by_frame.count(f->first)) {
      rep.last_frame = f->first;
      break;
    }
  if (have_theta) {
    const Rotation a = rotations_at(tracked, rep.last_frame), b = rotations_at(truth, rep.last_frame);
    rep.rm_last_deg = a.rm, rep.rm_last_truth_deg = b.rm;
    rep.rm_relative_error = (a.rm - b.rm) / b.rm;
    rep.rotation_ratio = a.ratio, rep.rotation_ratio_truth = b.ratio;
    rep.rotation_ratio_relative_error = (a.ratio - b.ratio) / b.ratio;
  }
}

}  // namespace

void EvaluateOptions::validate() const {
  if (!(match_radius_px >= 0)) throw Error("evaluate.match_radius_px: expected a radius >= 0 px (0 = half the small radius)");
}

EvaluateReport evaluate_tracking(const CsvTable& tracked_table, const CsvTable& truth_table, const EvaluateOptions& options) {
  options.validate();
  check_truth_columns(truth_table);
  const std::vector<Row> tracked = load(tracked_table), truth = load(truth_table);
  EvaluateReport rep;
  // Truth stickers within kTruthBorderBandPx of the image border (either side) are optional:
  // finding one is not a false positive, missing one is not a miss.
  auto required = [](const Row& t) { return t.border_px >= kTruthBorderBandPx; };
  rep.truth_features = std::count_if(truth.begin(), truth.end(), required);
  rep.tracked_features = static_cast<long long>(tracked.size());
  const double match_r = match_radius(options, truth, truth_table);
  const RowsByFrame truth_by_frame = rows_by_frame(truth), tracked_by_frame = rows_by_frame(tracked);
  rep.frames = static_cast<long long>(truth_by_frame.size());
  require_common_frames(tracked_by_frame, truth_by_frame, tracked_table, truth_table);
  const Scored have = scored_columns(tracked_table, truth_table);
  MatchSums sums;
  long long matched_optional = 0;
  for (const auto& [frame, tids] : truth_by_frame) {
    auto it = tracked_by_frame.find(frame);
    if (it == tracked_by_frame.end()) continue;
    for (const Pair& p : match_frame(tracked, truth, it->second, tids, match_r)) {
      if (!required(truth[p.t])) ++matched_optional;
      else sums.add(tracked[p.f], truth[p.t], p.d2, frame, have, rep);
    }
  }
  metrics_into(sums, matched_optional, have, rep);
  if (have.ids) {
    rep.track_changes = identity_changes(sums.by_track);
    rep.truth_splits = identity_changes(sums.by_truth);
    rep.identity_switches = rep.track_changes + rep.truth_splits;
  }
  if (!truth_by_frame.empty()) last_frame_rotations_into(tracked, truth, tracked_by_frame, truth_by_frame, have.theta, rep);
  return rep;
}

std::string EvaluateReport::brief_report() const {
  // Each part only when its columns were there: a table without `particle` or `theta` says what
  // is not scored instead of printing "identity switches -1" or "+nan %".
  std::string out;
  char buf[512];
  auto add = [&](const char* format, auto... values) {
    std::snprintf(buf, sizeof buf, format, values...);
    out += buf;
  };
  add("frames %lld, truth %lld, tracked %lld, recall %.5f, precision %.5f", frames, truth_features, tracked_features,
      recall, precision);
  if (matched > 0) add(", centre RMS %.4g px (max %.4g)", centre_rms_px, centre_max_px);
  if (std::isfinite(radius_rms_px)) add(", radius RMS %.4g px (bias %+.4g)", radius_rms_px, radius_bias_px);
  if (std::isfinite(size_accuracy)) add(", size acc %.5f", size_accuracy);
  if (std::isfinite(orientation_rms_deg))
    add(", orientation RMS %.4g deg (p99 %.4g, >10deg %lld, coverage %.5f)", orientation_rms_deg, orientation_p99_deg,
        orientation_outliers, angle_coverage);
  else
    out += ", orientations not scored (no matched sticker with an angle in both tables)";
  if (identity_switches >= 0)
    add(", identity switches %lld", identity_switches);
  else
    out += ", identities not scored (a `particle` column is missing)";
  if (std::isfinite(rm_last_deg) && std::isfinite(rm_last_truth_deg)) {
    add(", r_m(last) %.4f vs %.4f deg", rm_last_deg, rm_last_truth_deg);
    if (std::isfinite(rm_relative_error)) add(" (%+.3f %%)", 100 * rm_relative_error);
  } else {
    out += ", rotations not scored (a `theta` column is missing, or no rotation is measured at frame " +
           std::to_string(last_frame) + ")";
  }
  if (std::isfinite(rotation_ratio) && std::isfinite(rotation_ratio_truth)) {
    add(", rotation ratio %.4f vs %.4f", rotation_ratio, rotation_ratio_truth);
    if (std::isfinite(rotation_ratio_relative_error)) add(" (%+.3f %%)", 100 * rotation_ratio_relative_error);
  }
  if (std::isfinite(position_rms_mm)) add(", position RMS %.4g mm (max %.4g)", position_rms_mm, position_max_mm);
  return out;
}

nlohmann::json EvaluateReport::to_json() const {
  auto v = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return {{"frames", frames},
          {"truth_features", truth_features},
          {"tracked_features", tracked_features},
          {"matched", matched},
          {"optional_matched_at_border", optional_matched},
          {"recall", v(recall)},
          {"precision", v(precision)},
          {"centre_rms_px", v(centre_rms_px)},
          {"centre_max_px", v(centre_max_px)},
          {"radius_rms_px", v(radius_rms_px)},
          {"radius_bias_px", v(radius_bias_px)},
          {"size_accuracy", v(size_accuracy)},
          {"angle_pairs", angle_pairs},
          {"angle_coverage", v(angle_coverage)},
          {"orientation_rms_deg", v(orientation_rms_deg)},
          {"orientation_max_deg", v(orientation_max_deg)},
          {"orientation_p99_deg", v(orientation_p99_deg)},
          {"orientation_outliers_over_10deg", orientation_outliers},
          {"identity_switches", identity_switches},
          {"track_changes", track_changes},
          {"truth_splits", truth_splits},
          {"last_frame", last_frame},
          {"rm_last_deg", v(rm_last_deg)},
          {"rm_last_truth_deg", v(rm_last_truth_deg)},
          {"rm_relative_error", v(rm_relative_error)},
          {"rotation_ratio", v(rotation_ratio)},
          {"rotation_ratio_truth", v(rotation_ratio_truth)},
          {"rotation_ratio_relative_error", v(rotation_ratio_relative_error)},
          {"theta_rms_deg", v(theta_rms_deg)},
          {"position_rms_mm", v(position_rms_mm)},
          {"position_max_mm", v(position_max_mm)}};
}

const Feature* nearest_feature(const std::vector<Feature>& found, double x, double y, double within) {
  const Feature* best = nullptr;
  double best_distance = within;
  for (const Feature& f : found) {
    const double d = std::hypot(f.x - x, f.y - y);
    if (d < best_distance) best_distance = d, best = &f;
  }
  return best;
}

}  // namespace biax::synthetic
