#include "biax/common/figure.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"

namespace biax {
namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\'') out += "''";  // gnuplot single-quoted string
    else out += c;
  }
  return out;
}

}  // namespace

bool run_gnuplot(const std::filesystem::path& script) {
  static const bool have_gnuplot = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
  if (!have_gnuplot) {
    spdlog::warn("gnuplot not found: figure data and script kept, not rendered ({})", script.string());
    return false;
  }
  const std::string command = "cd '" + script.parent_path().string() + "' && gnuplot '" +
                              script.filename().string() + "' >/dev/null 2>&1";
  const bool ok = std::system(command.c_str()) == 0;
  if (!ok) spdlog::warn("gnuplot failed on {}", script.string());
  return ok;
}

FigureFiles write_figure(const std::filesystem::path& dir, const std::string& stem,
                         const PlotSpec& spec) {
  ensure_directory(dir);
  FigureFiles files;
  files.data = dir / (stem + ".dat");
  files.script = dir / (stem + ".gp");
  files.svg = dir / (stem + ".svg");
  files.png = dir / (stem + ".png");

  std::ostringstream data;
  data << "# " << spec.title << "\n";
  for (std::size_t s = 0; s < spec.series.size(); ++s) {
    const PlotSeries& series = spec.series[s];
    if (s) data << "\n\n";  // gnuplot `index s` selects block s
    data << "# series " << s << ": " << series.title << "\n# x y\n";
    const std::size_t n = std::min(series.x.size(), series.y.size());
    char buf[96];
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isnan(series.x[i]) || std::isnan(series.y[i])) {
        data << "\n";  // gap in a line
        continue;
      }
      std::snprintf(buf, sizeof buf, "%.9g %.9g\n", series.x[i], series.y[i]);
      data << buf;
    }
    if (n == 0) data << "nan nan\n";  // keep the block so `index` stays aligned
  }
  write_file_atomic(files.data, data.str());

  std::ostringstream gp;
  gp << "# Figure: " << spec.title << "\n# Restyle freely, then run: gnuplot " << stem << ".gp\n";
  gp << "set encoding utf8\n";
  gp << "set title '" << escape(spec.title) << "'\n";
  gp << "set xlabel '" << escape(spec.xlabel) << "'\n";
  gp << "set ylabel '" << escape(spec.ylabel) << "'\n";
  bool uses_y2 = false;
  for (const auto& series : spec.series) uses_y2 = uses_y2 || series.second_axis;
  if (uses_y2) gp << "set y2label '" << escape(spec.y2label) << "'\nset y2tics\nset ytics nomirror\n";
  if (spec.log_x) gp << "set logscale x\n";
  if (spec.log_y) gp << "set logscale y\n";
  gp << "set grid\nset key top left box opaque\n";
  for (const auto& line : spec.extra_commands) gp << line << "\n";
  gp << "plot_all = \"";
  std::ostringstream plot;
  plot << "plot ";
  for (std::size_t s = 0; s < spec.series.size(); ++s) {
    const PlotSeries& series = spec.series[s];
    plot << (s ? ", " : "") << "'" << stem << ".dat' index " << s << " using 1:2 with "
         << series.style << (series.second_axis ? " axes x1y2" : "") << " title '"
         << escape(series.title) << "'";
  }
  std::string plot_line = plot.str();
  std::string escaped;
  for (char c : plot_line) {
    if (c == '"' || c == '\\') escaped += '\\';
    escaped += c;
  }
  gp << escaped << "\"\n";
  gp << "set terminal svg size " << spec.width_px << "," << spec.height_px << " dynamic enhanced font 'Sans,12'\n";
  gp << "set output '" << stem << ".svg'\n@plot_all\nunset output\n";
  gp << "set terminal pngcairo size " << spec.width_px << "," << spec.height_px << " enhanced font 'Sans,11'\n";
  gp << "set output '" << stem << ".png'\n@plot_all\nunset output\n";
  write_file_atomic(files.script, gp.str());

  files.rendered = run_gnuplot(files.script);
  return files;
}

}  // namespace biax
