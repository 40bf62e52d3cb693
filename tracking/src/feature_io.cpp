#include "biax/tracking/feature_io.h"

#include <algorithm>
#include <charconv>
#include <string>
#include <cmath>
#include <numeric>
#include <optional>

#include "biax/common/error.h"

namespace biax::tracking {
namespace {

double optional_number(const CsvTable& t, std::size_t row, const std::optional<std::size_t>& col,
                       double fallback) {
  return col ? t.number(row, *col) : fallback;
}

Feature read_feature_row(const CsvTable& t, std::size_t i, std::size_t c_frame, std::size_t c_x,
                         std::size_t c_y, const std::optional<std::size_t> optional_cols[5]) {
  Feature f;
  f.frame = t.integer(i, c_frame);
  f.x = t.number(i, c_x);
  f.y = t.number(i, c_y);
  f.r = optional_number(t, i, optional_cols[0], 0.0);
  const double size = optional_number(t, i, optional_cols[1], -1.0);
  f.size = std::isfinite(size) && std::fabs(size) < 2147483647.0 ? static_cast<int>(size) : -1;  // no UB cast
  f.edge_residual = optional_number(t, i, optional_cols[2], 0.0);
  f.angle = optional_number(t, i, optional_cols[3], kNaN);
  f.dot_confidence = optional_number(t, i, optional_cols[4], 0.0);
  if (!std::isfinite(f.x) || !std::isfinite(f.y))
    throw Error(t.source + ":" + std::to_string(t.line_numbers[i]) + ": columns x, y: expected finite numbers");
  return f;
}

// The big tables (tens of thousands of rows per sequence) are formatted into one buffer with
// integer conversions (numbers in fixed point, 6 decimals, trailing zeros dropped; "nan"), many
// times faster than snprintf per cell, and written in one go through AtomicFile.
class FastRows {
 public:
  explicit FastRows(std::size_t rows) { text_.reserve(rows * 96); }
  FastRows& header(const char* line) {
    text_ += line;
    text_ += '\n';
    return *this;
  }
  FastRows& operator<<(double v) {
    separator();
    if (std::isnan(v)) {
      text_ += "nan";
      return *this;
    }
    // Fixed point with 6 decimals (1e-6 px or degree, far below any measurement's error), written
    // with integer conversions: 5x faster than to_chars(general, 10), which formatted most of a
    // 40-frame run's write stage. Exact to the 6th decimal below 2^53 / 1e6 (~9e9); beyond 1e12
    // (never a pixel or a degree), general notation.
    char buf[40];
    char* end = buf;
    if (std::abs(v) < 1e12) {
      long long q = std::llround(v * 1e6);
      if (q < 0) *end++ = '-', q = -q;
      end = std::to_chars(end, buf + sizeof buf, q / 1000000).ptr;
      long long frac = q % 1000000;
      if (frac) {
        *end++ = '.';
        int digits = 6;
        while (frac % 10 == 0) frac /= 10, --digits;
        for (int k = digits - 1; k >= 0; --k, frac /= 10) end[k] = static_cast<char>('0' + frac % 10);
        end += digits;
      }
    } else {
      end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10).ptr;
    }
    text_.append(buf, end);
    return *this;
  }
  FastRows& operator<<(long long v) {
    separator();
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    text_.append(buf, r.ptr);
    return *this;
  }
  FastRows& operator<<(int v) { return *this << static_cast<long long>(v); }
  void end_row() {
    text_ += '\n';
    first_ = true;
  }
  void write(const std::filesystem::path& path) const { write_file_atomic(path, text_); }

 private:
  void separator() {
    if (!first_) text_ += ',';
    first_ = false;
  }
  std::string text_;
  bool first_ = true;
};

}  // namespace

void write_features_csv(const std::filesystem::path& path, const std::vector<Feature>& features) {
  FastRows w(features.size());
  w.header("frame,x,y,r,size,edge_residual,angle,dot_confidence");
  for (const Feature& f : features) {
    w << f.frame << f.x << f.y << f.r << f.size << f.edge_residual << f.angle << f.dot_confidence;
    w.end_row();
  }
  w.write(path);
}

std::vector<Feature> read_features_csv(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t c_frame = t.column("frame"), c_x = t.column("x"), c_y = t.column("y");
  const std::optional<std::size_t> cols[5] = {t.find_column("r"), t.find_column("size"),
                                              t.find_column("edge_residual"), t.find_column("angle"),
                                              t.find_column("dot_confidence")};
  std::vector<Feature> out;
  out.reserve(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) out.push_back(read_feature_row(t, i, c_frame, c_x, c_y, cols));
  return out;
}

void write_trajectories_csv(const std::filesystem::path& path, const std::vector<TrackedFeature>& rows,
                            const std::vector<cv::Point2d>* positions_mm) {
  if (positions_mm && positions_mm->size() != rows.size())
    throw Error("write_trajectories_csv: expected one mm position per row");
  std::vector<std::size_t> order(rows.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto& fa = rows[a];
    const auto& fb = rows[b];
    return fa.feature.frame != fb.feature.frame ? fa.feature.frame < fb.feature.frame
                                                : fa.particle < fb.particle;
  });
  FastRows w(rows.size());
  w.header(positions_mm ? "frame,particle,x,y,r,size,angle,theta,edge_residual,dot_confidence,x_mm,y_mm"
                        : "frame,particle,x,y,r,size,angle,theta,edge_residual,dot_confidence");
  for (std::size_t k : order) {
    const TrackedFeature& t = rows[k];
    const Feature& f = t.feature;
    w << f.frame << t.particle << f.x << f.y << f.r << f.size << f.angle << t.theta
      << f.edge_residual << f.dot_confidence;
    if (positions_mm) w << (*positions_mm)[k].x << (*positions_mm)[k].y;
    w.end_row();
  }
  w.write(path);
}

std::vector<TrackedFeature> read_trajectories_csv(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t c_frame = t.column("frame"), c_x = t.column("x"), c_y = t.column("y");
  const std::size_t c_particle = t.column("particle");
  const auto c_theta = t.find_column("theta");
  const std::optional<std::size_t> cols[5] = {t.find_column("r"), t.find_column("size"),
                                              t.find_column("edge_residual"), t.find_column("angle"),
                                              t.find_column("dot_confidence")};
  std::vector<TrackedFeature> out;
  out.reserve(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    TrackedFeature tf;
    tf.feature = read_feature_row(t, i, c_frame, c_x, c_y, cols);
    tf.particle = t.integer(i, c_particle);
    tf.theta = optional_number(t, i, c_theta, kNaN);
    out.push_back(tf);
  }
  return out;
}

CsvTable link_table(const CsvTable& table, const LinkOptions& options, LinkSummary* summary) {
  const std::size_t c_frame = table.column("frame"), c_x = table.column("x"), c_y = table.column("y");
  std::vector<LinkPoint> points(table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    points[i] = {table.integer(i, c_frame), table.number(i, c_x), table.number(i, c_y)};
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
      throw Error(table.source + ":" + std::to_string(table.line_numbers[i]) +
                  ": columns x, y: expected finite numbers");
  }
  const std::vector<long long> ids = link_positions(points, options, summary);
  CsvTable out = table;
  std::size_t c_particle;
  if (auto c = table.find_column("particle")) {
    c_particle = *c;
  } else {
    c_particle = out.columns.size();
    out.columns.push_back("particle");
    for (auto& row : out.rows) row.emplace_back();
  }
  for (std::size_t i = 0; i < out.size(); ++i) out.rows[i][c_particle] = std::to_string(ids[i]);
  return out;
}

void write_csv_table(const std::filesystem::path& path, const CsvTable& table) {
  AtomicFile file(path);
  auto& s = file.stream();
  auto cell = [&](const std::string& v) {
    if (v.find_first_of(",\"\n") == std::string::npos) {
      s << v;
      return;
    }
    s << '"';
    for (char c : v) s << (c == '"' ? std::string("\"\"") : std::string(1, c));
    s << '"';
  };
  for (std::size_t j = 0; j < table.columns.size(); ++j) {
    if (j) s << ',';
    cell(table.columns[j]);
  }
  s << '\n';
  for (const auto& row : table.rows) {
    for (std::size_t j = 0; j < row.size(); ++j) {
      if (j) s << ',';
      cell(row[j]);
    }
    s << '\n';
  }
  file.commit();
}

}  // namespace biax::tracking
