#include "biax/tracking/kinematics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <spdlog/spdlog.h>

#include "biax/common/csv.h"
#include "biax/common/error.h"

namespace biax::tracking {

std::vector<FrameKinematics> compute_kinematics(const std::vector<TrackedFeature>& rows,
                                                const std::vector<long long>& frames_in) {
  std::vector<long long> frames = frames_in;
  if (frames.empty())
    for (const auto& r : rows) frames.push_back(r.feature.frame);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  struct Sums {
    FrameKinematics k;
    double all = 0, small = 0, big = 0;
  };
  std::map<long long, Sums> by_frame;
  for (long long f : frames) by_frame[f].k.frame = f;
  for (const auto& r : rows) {
    auto it = by_frame.find(r.feature.frame);
    if (it == by_frame.end()) continue;
    Sums& s = it->second;
    ++s.k.features;
    if (!std::isfinite(r.theta)) continue;
    const double a = std::abs(r.theta);
    ++s.k.tracked;
    s.all += a;
    if (r.feature.size == 0) ++s.k.tracked_small, s.small += a;
    if (r.feature.size == 1) ++s.k.tracked_big, s.big += a;
  }
  std::vector<FrameKinematics> out;
  out.reserve(by_frame.size());
  for (auto& [f, s] : by_frame) {
    FrameKinematics k = s.k;
    if (k.tracked) k.r_m_deg = s.all / k.tracked;
    if (k.tracked_small) k.r_m_small_deg = s.small / k.tracked_small;
    if (k.tracked_big) k.r_m_big_deg = s.big / k.tracked_big;
    if (std::isfinite(k.r_m_small_deg) && std::isfinite(k.r_m_big_deg) && k.r_m_big_deg > 0)
      k.rotation_ratio = k.r_m_small_deg / k.r_m_big_deg;
    out.push_back(k);
  }
  return out;
}

long long LoadLog::find(long long frame) const {
  auto it = std::lower_bound(frames.begin(), frames.end(), frame);
  return it != frames.end() && *it == frame ? it - frames.begin() : -1;
}

int LoadLog::column(const std::string& name) const {
  for (std::size_t j = 0; j < columns.size(); ++j)
    if (columns[j] == name) return static_cast<int>(j);
  return -1;
}

LoadLog read_load_log(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t c_frame = t.column("frame");
  LoadLog log;
  log.source = path.string();
  std::vector<std::size_t> cols;
  for (std::size_t j = 0; j < t.columns.size(); ++j)
    if (j != c_frame) {
      log.columns.push_back(t.columns[j]);
      cols.push_back(j);
    }
  std::vector<std::pair<long long, std::vector<double>>> rows;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t.integer(i, c_frame) < 0) continue;  // a load-log entry between photographs
    std::vector<double> v;
    for (std::size_t j : cols) v.push_back(t.number_or_missing(i, j));  // an empty cell is NaN, as "nan" is
    rows.push_back({t.integer(i, c_frame), std::move(v)});
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i && rows[i].first == rows[i - 1].first)
      throw_input_error(log.source, "frame", "each frame once, got frame " + std::to_string(rows[i].first) + " twice");
    log.frames.push_back(rows[i].first);
    log.values.push_back(std::move(rows[i].second));
  }
  return log;
}

void check_load_frames(const LoadLog& loads, const std::vector<FrameKinematics>& kinematics,
                       std::vector<std::string>& warnings) {
  if (kinematics.empty()) return;
  std::vector<long long> missing;
  for (const auto& k : kinematics)
    if (loads.find(k.frame) < 0) missing.push_back(k.frame);
  const auto range = [](long long a, long long b) { return std::to_string(a) + "-" + std::to_string(b); };
  const std::string tracked = range(kinematics.front().frame, kinematics.back().frame);
  if (missing.size() == kinematics.size())
    throw_input_error(loads.source, "frame",
                      "the tracked frames (" + tracked + "), got " +
                          (loads.frames.empty() ? std::string("no rows")
                                                : "frames " + range(loads.frames.front(), loads.frames.back())) +
                          ": no tracked frame has loads");
  if (missing.empty()) return;
  std::string list;
  for (std::size_t k = 0; k < missing.size() && k < 10; ++k) list += (k ? ", " : "") + std::to_string(missing[k]);
  if (missing.size() > 10) list += ", ... (" + std::to_string(missing.size()) + " in all)";
  const std::string w = loads.source + ": no loads for tracked frame(s) " + list + ": their strain columns in rotation.csv are empty";
  spdlog::warn("{}", w);
  warnings.push_back(w);
}

void write_rotation_csv(const std::filesystem::path& path, const std::vector<FrameKinematics>& kinematics,
                        const LoadLog* loads) {
  std::vector<std::string> header = {"frame", "features", "tracked", "tracked_small", "tracked_big",
                                     "r_m", "r_m_small", "r_m_big", "rotation_ratio"};
  if (loads)
    for (const auto& c : loads->columns) header.push_back(c);
  CsvWriter w(path, header);
  w.set_missing_text("");  // never "nan": an empty cell is a value not measured
  for (const auto& k : kinematics) {
    w << k.frame << k.features << k.tracked << k.tracked_small << k.tracked_big << k.r_m_deg
      << k.r_m_small_deg << k.r_m_big_deg << k.rotation_ratio;
    if (loads) {
      const long long i = loads->find(k.frame);
      for (std::size_t j = 0; j < loads->columns.size(); ++j) w << (i >= 0 ? loads->values[i][j] : kNaN);
    }
    w.end_row();
  }
  w.commit();
}

}  // namespace biax::tracking
