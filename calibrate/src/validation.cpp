#include "biax/calibrate/validation.h"

#include <algorithm>
#include <cmath>

#include "biax/common/error.h"

namespace biax::calibrate {

void ValidationOptions::validate() const {
  if (!(cs_window_start >= 0 && cs_window_end > cs_window_start))
    throw Error("validation: cs_window_start, cs_window_end: expected 0 <= start < end");
  for (auto [value, name] : {std::pair{tolerance_cs_q_over_p, "tolerance_cs_q_over_p"},
                             {tolerance_final_eps_v, "tolerance_final_eps_v"},
                             {tolerance_r_m_at_20, "tolerance_r_m_at_20"},
                             {tolerance_rms_q_over_p, "tolerance_rms_q_over_p"},
                             {tolerance_rms_eps_v, "tolerance_rms_eps_v"},
                             {tolerance_rms_r_m_deg, "tolerance_rms_r_m_deg"}})
    if (!(value > 0)) throw Error(std::string("validation: ") + name + ": expected a positive tolerance");
  if (!(curve_smoothing >= 0 && curve_smoothing < 0.5))
    throw Error("validation: curve_smoothing: expected an eps_s window in [0, 0.5)");
}

namespace {

// Centred moving average over an eps_s window (the curve's own samples within +- width / 2;
// NaN samples are left out of the averages and stay NaN themselves).
std::vector<double> smoothed(const std::vector<double>& eps_s, const std::vector<double>& v, double width) {
  if (width <= 0) return v;
  std::vector<double> out(v.size());
  std::size_t lo = 0, hi = 0;
  double sum = 0;
  long long count = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    while (hi < v.size() && eps_s[hi] <= eps_s[i] + 0.5 * width) {
      if (std::isfinite(v[hi])) sum += v[hi], ++count;
      ++hi;
    }
    while (eps_s[lo] < eps_s[i] - 0.5 * width) {
      if (std::isfinite(v[lo])) sum -= v[lo], --count;
      ++lo;
    }
    out[i] = std::isfinite(v[i]) && count > 0 ? sum / static_cast<double>(count) : v[i];
  }
  return out;
}

// The samples of `c` within [first, last], each quantity smoothed over them, before the
// resampling onto the comparison grid: a load log sampled every 0.01 % of eps_s is then averaged,
// not aliased by the grid's 100 points; both curves are cut to the common range first, so their
// windows end alike at its ends. (On the full-size hexagon validation the RMS of q/p is the same
// either way, 0.063: the difference is the other packing's, not sampling.)
Curves smoothed_within(const Curves& c, double first, double last, double width) {
  // From the last sample at or before `first` to the first at or after `last`, so the cut curve
  // still covers the range.
  std::size_t begin = 0, end = c.eps_s.size();
  while (begin + 1 < c.eps_s.size() && c.eps_s[begin + 1] <= first) ++begin;
  while (end > begin + 1 && c.eps_s[end - 2] >= last) --end;
  Curves cut;
  for (std::size_t i = begin; i < end; ++i) {
    cut.eps_s.push_back(c.eps_s[i]);
    cut.q_over_p.push_back(c.q_over_p[i]);
    cut.eps_v.push_back(c.eps_v[i]);
    cut.r_m_deg.push_back(c.r_m_deg[i]);
  }
  if (cut.eps_s.size() < 2) return c;  // too few inside: resample the raw curve
  cut.q_over_p = smoothed(cut.eps_s, cut.q_over_p, width);
  cut.eps_v = smoothed(cut.eps_s, cut.eps_v, width);
  cut.r_m_deg = smoothed(cut.eps_s, cut.r_m_deg, width);
  return cut;
}

}  // namespace

CurveMetrics curve_metrics(const Curves& c, const ValidationOptions& o, const std::string& source) {
  if (c.eps_s.size() < 2) throw Error(source + ": expected a shear curve with at least two points");
  if (c.q_over_p.size() != c.eps_s.size() || c.eps_v.size() != c.eps_s.size() || c.r_m_deg.size() != c.eps_s.size())
    throw Error(source + ": expected q/p, eps_v and r_m at every eps_s of the curve");
  if (c.eps_s.back() < o.cs_window_end - 1e-9)
    throw Error(source + ": eps_s: expected the test to reach the end of the critical-state window (" +
                format_number(o.cs_window_end) + "), it ends at " + format_number(c.eps_s.back()));
  CurveMetrics m;
  double sum_q = 0, sum_v = 0;
  int count = 0;
  for (std::size_t i = 0; i < c.eps_s.size(); ++i)
    if (c.eps_s[i] >= o.cs_window_start - 1e-12 && c.eps_s[i] <= o.cs_window_end + 1e-12) {
      sum_q += c.q_over_p[i];
      sum_v += c.eps_v[i];
      ++count;
    }
  if (count == 0) throw Error(source + ": no point inside the critical-state window");
  m.cs_q_over_p = sum_q / count;
  m.cs_eps_v = sum_v / count;
  m.final_eps_v = c.eps_v.back();
  const GridCurves at20 = resample(c, {0.20}, source);
  m.r_m_at_20 = at20.r_m_deg[0];
  return m;
}

ValidationResult compare_curves(const Curves& exp, const Curves& sim, const ValidationOptions& o) {
  o.validate();
  const CurveMetrics me = curve_metrics(exp, o, "experiment");
  const CurveMetrics ms = curve_metrics(sim, o, "simulation");
  ValidationResult result;
  auto add = [&](std::string name, std::string unit, double e, double s, double tol, bool relative) {
    Metric m{std::move(name), std::move(unit), e, s, 0, tol, relative, false};
    m.difference = relative ? (s - e) / std::abs(e) : s - e;
    m.pass = std::abs(m.difference) <= tol;
    result.metrics.push_back(m);
  };
  add("critical-state q/p", "-", me.cs_q_over_p, ms.cs_q_over_p, o.tolerance_cs_q_over_p, true);
  add("final eps_v", "-", me.final_eps_v, ms.final_eps_v, o.tolerance_final_eps_v, false);
  add("r_m at eps_s = 20 %", "deg", me.r_m_at_20, ms.r_m_at_20, o.tolerance_r_m_at_20, true);

  // Whole curves: RMS difference over the grid both cover.
  const double first = std::max(exp.eps_s.front(), sim.eps_s.front());
  const double last = std::min(exp.eps_s.back(), sim.eps_s.back());
  const auto grid = make_grid(first, last, 100);
  const GridCurves ge = resample(smoothed_within(exp, first, last, o.curve_smoothing), grid, "experiment");
  const GridCurves gs = resample(smoothed_within(sim, first, last, o.curve_smoothing), grid, "simulation");
  auto rms = [&](const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(s / static_cast<double>(a.size()));
  };
  auto add_rms = [&](std::string name, std::string unit, double value, double tol) {
    result.metrics.push_back({std::move(name), std::move(unit), 0, 0, value, tol, false, value <= tol});
  };
  add_rms("RMS of q/p curve", "-", rms(ge.q_over_p, gs.q_over_p), o.tolerance_rms_q_over_p);
  add_rms("RMS of eps_v curve", "-", rms(ge.eps_v, gs.eps_v), o.tolerance_rms_eps_v);
  add_rms("RMS of r_m curve", "deg", rms(ge.r_m_deg, gs.r_m_deg), o.tolerance_rms_r_m_deg);
  result.pass = std::all_of(result.metrics.begin(), result.metrics.end(), [](const Metric& m) { return m.pass; });
  return result;
}

}  // namespace biax::calibrate
