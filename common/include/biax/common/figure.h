#pragma once
// Figures as gnuplot data + script + rendered SVG/PNG, so a user can restyle any figure by
// editing <stem>.gp and running `gnuplot <stem>.gp` in that folder.
#include <filesystem>
#include <string>
#include <vector>

namespace biax {

struct PlotSeries {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines lw 2";  // gnuplot "with" clause
  bool second_axis = false;          // plot against y2
};

struct PlotSpec {
  std::string title;
  std::string xlabel, ylabel, y2label;
  std::vector<PlotSeries> series;
  bool log_x = false, log_y = false;
  std::vector<std::string> extra_commands;  // raw gnuplot lines placed before `plot`
  int width_px = 800, height_px = 560;
};

struct FigureFiles {
  std::filesystem::path data, script, svg, png;
  bool rendered = false;  // false when gnuplot is missing or failed; data and script remain
};

// Writes <dir>/<stem>.dat, <stem>.gp and renders <stem>.svg and <stem>.png with gnuplot.
FigureFiles write_figure(const std::filesystem::path& dir, const std::string& stem,
                         const PlotSpec& spec);

// Runs gnuplot on an existing script in its own folder; false if gnuplot is missing or fails.
bool run_gnuplot(const std::filesystem::path& script);

}  // namespace biax
