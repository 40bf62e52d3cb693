// biax roundness [IMAGES...] --out DIR: Wadell roundness (docs/physics.md, "Definitions"; Zheng & Hryciw 2015) of the
// roundness study's shapes drawn at 600 dpi, or of binary particle images.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/analysis/particle_image.h"
#include "biax/analysis/roundness.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/common/run_info.h"
#include "biax/imageio/image_io.h"
#include "command.h"

namespace {

namespace fs = std::filesystem;

struct RoundnessArgs {
  std::vector<std::string> images;
  std::string out;
  bool force = false;
  std::vector<int> shapes = {5, 6, 7, 11, 13, 15, 20, 0};  // the study's, 0 = disk
  double dpi = 600, inscribed_diameter_mm = 10;
  int orientations = 8;
  biax::analysis::RoundnessOptions options;
  bool simplified = false;                                // the simpler alternative of every step
  bool former = false;                                    // --former, the deprecated name of --simplified
  bool wadell_rs = false;                                 // the wadell_rs port's variants
  bool write_shapes = false;                              // the drawn rasters as <name>_aK.png (for a peer port)
  std::vector<std::pair<std::string, std::string>> variants;  // --smoothing etc., applied after --simplified
};

struct Measured {
  std::string name;
  int corners = -1;  // -1: a user image
  double mean = 0, sd = 0, min = 0, max = 0;  // R over the orientations (an image: its R)
  biax::analysis::RoundnessResult result;     // a drawn shape: at angle 0
  cv::Mat image;
};

std::string shape_name(int corners) {
  return corners == 0 ? "disk" : "polygon_" + std::string(corners < 10 ? "0" : "") + std::to_string(corners);
}

// --simplified or --wadell-rs as the base (keeping --span, --tolerance, --factor), then each variant flag.
void resolve_options(RoundnessArgs& a) {
  if (a.former) {
    spdlog::warn("biax roundness: --former is deprecated, use --simplified");
    a.simplified = true;
  }
  if (a.simplified && a.wadell_rs) throw biax::Error("biax roundness: --simplified, --wadell-rs: expected one of them, not both");
  if (a.simplified || a.wadell_rs) {
    const auto numbers = a.options;
    a.options = a.simplified ? biax::analysis::RoundnessOptions::simplified() : biax::analysis::RoundnessOptions::wadell_rs();
    a.options.loess_span = numbers.loess_span, a.options.line_tolerance_px = numbers.line_tolerance_px,
    a.options.circle_factor = numbers.circle_factor;
  }
  for (const auto& [key, value] : a.variants)
    if (!value.empty()) biax::analysis::set_roundness_option(a.options, key, value, "biax roundness");
  a.options.validate("biax roundness");
}

// The drawn shapes' inscribed diameter in pixels.
double check_drawing_args(const RoundnessArgs& a) {
  if (!(a.dpi > 0 && std::isfinite(a.dpi))) throw biax::Error("biax roundness: --dpi: expected a finite resolution > 0");
  if (!(a.inscribed_diameter_mm > 0 && std::isfinite(a.inscribed_diameter_mm)))
    throw biax::Error("biax roundness: --inscribed-diameter-mm: expected a finite diameter > 0");
  const double drawn_px = a.inscribed_diameter_mm / 25.4 * a.dpi;
  if (a.images.empty() && !(drawn_px >= 8 && drawn_px <= 4000))
    throw biax::Error("biax roundness: --dpi, --inscribed-diameter-mm: expected a drawn diameter of 8 to 4000 px, got " +
                      std::to_string(drawn_px));
  if (a.images.empty() && a.shapes.empty()) throw biax::Error("biax roundness: --shapes: expected at least one shape (or images)");
  for (std::size_t i = 0; i < a.shapes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (a.shapes[i] == a.shapes[j]) throw biax::Error("biax roundness: --shapes: expected each shape once, " + std::to_string(a.shapes[i]) + " is twice");
  return drawn_px;
}

std::vector<Measured> measure_shapes(const RoundnessArgs& a, double d_px) {
  std::vector<Measured> measured;
  for (int c : a.shapes) {
    Measured m;
    m.corners = c;
    m.name = shape_name(c);
    try {
      auto p = biax::analysis::polygon_roundness(c, d_px, a.orientations, a.options);
      m.mean = p.mean, m.sd = p.sd, m.min = p.min, m.max = p.max;
      m.result = std::move(p.first);
      m.image = p.first_image;
    } catch (const biax::Error& e) {
      throw biax::Error(m.name + ": " + e.what());
    }
    measured.push_back(std::move(m));
  }
  return measured;
}

// The rasters measure_shapes measured, particle white on black, one per orientation (K as in
// polygon_roundness: angle K x symmetry / orientations).
void write_shape_rasters(const RoundnessArgs& a, double d_px) {
  for (int c : a.shapes) {
    const double symmetry = 2 * 3.14159265358979323846 / (c ? c : 1);
    const std::string name = shape_name(c);
    for (int k = 0; k < a.orientations; ++k)
      biax::imageio::write_image_atomic(fs::path(a.out) / (name + "_a" + std::to_string(k) + ".png"),
                                         biax::analysis::polygon_image(c, d_px, symmetry * k / a.orientations));
  }
}

std::vector<Measured> measure_images(const RoundnessArgs& a) {
  std::vector<Measured> measured;
  for (const auto& path : a.images) {
    const std::string bytes = biax::read_file(path);
    const cv::Mat img = biax::imageio::decode(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), path);
    const biax::analysis::BinaryParticleImage bin = biax::analysis::binarise_particle_image(img, path);
    if (bin.grey_fraction > 0.01)
      spdlog::warn("{}: not a binary image ({:.1f} % of its pixels are grey); thresholded at {} of 255", path,
                   100 * bin.grey_fraction, bin.threshold);
    Measured m;
    m.name = fs::path(path).stem().string();
    for (const auto& other : measured)
      if (other.name == m.name)
        throw biax::Error(path + ": expected image names that differ (their outputs are named after them), " + m.name +
                          " is twice");
    m.image = bin.binary;
    try {
      m.result = biax::analysis::wadell_roundness(bin.binary, a.options);
      m.mean = m.min = m.max = m.result.roundness;
    } catch (const biax::Error& e) {
      throw biax::Error(path + ": " + e.what());
    }
    measured.push_back(std::move(m));
  }
  return measured;
}

// roundness.csv, the check images and a line each on stdout; the figure's series (R against the
// corners of the drawn polygons).
biax::PlotSeries write_table(const RoundnessArgs& a, const std::vector<Measured>& measured) {
  const fs::path out(a.out);
  // roundness: the mean over the orientations (a drawn shape) or the image's; the radii and
  // counts are those of the check image (angle 0).
  biax::CsvWriter w(out / "roundness.csv", {"name", "corners", "roundness", "roundness_sd", "roundness_min", "roundness_max",
                                            "inscribed_radius_px", "mean_corner_radius_px", "corner_circles", "convex_key_points"});
  biax::PlotSeries series{"R, mean over the orientations (Zheng and Hryciw)", {}, {}, "linespoints lw 2 pt 7"};
  for (const auto& m : measured) {
    w << m.name << m.corners << m.mean << m.sd << m.min << m.max << m.result.inscribed_radius_px << m.result.mean_corner_radius_px
      << static_cast<long long>(m.result.corners.size()) << m.result.convex_key_points;
    w.end_row();
    biax::imageio::write_image_atomic(out / (m.name + "_roundness.png"), biax::analysis::draw_roundness(m.image, m.result));
    if (m.corners > 0) series.x.push_back(m.corners), series.y.push_back(m.mean);
    if (m.corners >= 0)
      std::printf("%-14s R = %.3f +- %.3f (%.3f .. %.3f over %d orientations)\n", m.name.c_str(), m.mean, m.sd, m.min, m.max,
                  a.orientations);
    else
      std::printf("%-14s R = %.3f  (%zu corner circles, mean radius %.2f px, inscribed radius %.2f px)\n", m.name.c_str(),
                  m.mean, m.result.corners.size(), m.result.mean_corner_radius_px, m.result.inscribed_radius_px);
  }
  w.commit();
  return series;
}

// roundness.{dat,gp,svg,png}: R against the corners, the disk's R as a dashed line.
void write_roundness_figure(const fs::path& out, const biax::PlotSeries& series, const std::vector<Measured>& measured) {
  biax::PlotSpec spec;
  spec.title = "Wadell roundness of regular polygons";
  spec.xlabel = "corners N_c";
  spec.ylabel = "R";
  spec.series = {series};
  for (const auto& m : measured)
    if (m.corners == 0) {
      std::ostringstream line;
      line << "set arrow from graph 0, first " << m.mean << " to graph 1, first " << m.mean
           << " nohead dt 2 lw 1.5 lc rgb '#555555'";
      spec.extra_commands.push_back(line.str());
      spec.extra_commands.push_back("set label 'disk' at graph 0.02, first " + std::to_string(m.mean) + " offset 0, 0.7");
    }
  biax::write_figure(out, "roundness", spec);
}

void write_summary(const RoundnessArgs& a, const std::vector<Measured>& measured) {
  nlohmann::json j;
  j["configuration"] = {{"loess_span", a.options.loess_span},
                        {"line_tolerance_px", a.options.line_tolerance_px},
                        {"circle_factor", a.options.circle_factor},
                        {"variants", [&] {
                           nlohmann::json v;
                           for (const auto& [key, name] : biax::analysis::roundness_option_names(a.options)) v[key] = name;
                           return v;
                         }()},
                        {"orientations", a.images.empty() ? nlohmann::json(a.orientations) : nlohmann::json(nullptr)},
                        {"dpi", a.images.empty() ? nlohmann::json(a.dpi) : nlohmann::json(nullptr)},
                        {"inscribed_diameter_mm", a.images.empty() ? nlohmann::json(a.inscribed_diameter_mm) : nlohmann::json(nullptr)}};
  for (const auto& m : measured)
    j["particles"].push_back({{"name", m.name},
                              {"corners", m.corners},
                              {"roundness", m.mean},
                              {"roundness_sd", m.sd},
                              {"inscribed_radius_px", m.result.inscribed_radius_px},
                              {"corner_radii_px", [&] {
                                 std::vector<double> r;
                                 for (const auto& c : m.result.corners) r.push_back(c.r);
                                 return r;
                               }()}});
  j["run"] = biax::run_metadata();
  biax::write_file_atomic(fs::path(a.out) / "summary.json", j.dump(2) + "\n");
}

void run(RoundnessArgs& a) {
  resolve_options(a);
  const double drawn_px = check_drawing_args(a);
  std::unique_ptr<biax::cli::OutputFolder> folder;  // taken once, before the first output
  std::vector<Measured> measured;
  if (a.images.empty()) {
    measured = measure_shapes(a, drawn_px);
    if (a.write_shapes) {
      folder = biax::cli::take_output_folder(a.out, "roundness", a.force);
      write_shape_rasters(a, drawn_px);
    }
  } else {
    measured = measure_images(a);
  }
  if (!folder) folder = biax::cli::take_output_folder(a.out, "roundness", a.force);
  const biax::PlotSeries series = write_table(a, measured);
  if (series.x.size() >= 2) write_roundness_figure(a.out, series, measured);
  write_summary(a, measured);
  folder->commit();
  std::printf("wrote %s/{roundness.csv, <name>_roundness.png, %ssummary.json}\n", a.out.c_str(),
              series.x.size() >= 2 ? "roundness.{dat,gp,svg,png}, " : "");
}

biax::cli::CommandRegistration reg(47, [](CLI::App& app) {
  auto a = std::make_shared<RoundnessArgs>();
  auto* sub = app.add_subcommand(
      "roundness",
      "Wadell roundness R = mean corner radius / largest inscribed radius, by computational geometry "
      "(Zheng & Hryciw 2015): of the roundness study's regular polygons and disk drawn as binary images "
      "(default), or of binary particle images. Writes roundness.csv, a check image per particle, a "
      "figure of R against the corners, and summary.json");
  sub->add_option("IMAGES", a->images, "Binary particle images (png, jpg, ...; the largest particle of each)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", a->out, "Output folder (created)")->required();
  sub->add_option("--shapes", a->shapes, "Corners of the shapes to draw (0: disk) [-] (default 5 6 7 11 13 15 20 0)")
      ->delimiter(',');
  sub->add_option("--dpi", a->dpi, "Resolution the shapes are drawn at [dots per inch] (default 600, as the study measures it)");
  sub->add_option("--inscribed-diameter-mm", a->inscribed_diameter_mm, "Inscribed diameter of the drawn shapes [mm] (default 10)");
  sub->add_option("--orientations", a->orientations, "Angles each drawn shape is measured at, over its symmetry angle [-] (default 8)")
      ->check(CLI::Range(1, 360));
  sub->add_option("--span", a->options.loess_span, "LOESS span: fraction of the boundary in each local fit [-] (default 0.07)");
  sub->add_option("--tolerance", a->options.line_tolerance_px, "Largest boundary deviation from its straight segments [px] (default 0.3)");
  sub->add_option("--factor", a->options.circle_factor,
                  "Corner circles hold no smoothed boundary point nearer their centre than this x their radius [-] (default 0.98)");
  sub->add_flag("--write-shapes", a->write_shapes,
                "Also write the drawn shapes' rasters, <name>_aK.png per orientation K (particle white on black), to run "
                "another implementation on the same pixels (bench/roundness/compare_peer.sh)");
  // The variants of each step (roundness.h); the names are the library's table.
  sub->add_flag("--simplified", a->simplified,
                "The simpler alternative of every step (local linear periodic LOESS, Douglas-Peucker, turn sign, boundary test "
                "with the tolerance, Kasa fit, greedy search, inscribed radius to the pixel edges); the flags below override it");
  // The flag's earlier name, kept so that scripts written with it still run; not in --help.
  sub->add_flag("--former", a->former, "Deprecated: --simplified")->group("");
  sub->add_flag("--wadell-rs", a->wadell_rs,
                "The wadell_rs port's variants where it departs from the original (its loess: unweighted local quadratics; "
                "turn sign, greedy search with >= 3 points, key-point test, algebraic fit); the flags below override it");
  const auto variant_names = biax::analysis::roundness_option_names(biax::analysis::RoundnessOptions{});
  a->variants.reserve(variant_names.size());  // the options hold references into it
  for (const auto& [key, name] : variant_names) {
    a->variants.emplace_back(key, "");
    std::string flag = "--" + key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    std::string choices;
    for (const auto& c : biax::analysis::roundness_option_choices(key)) choices += (choices.empty() ? "" : " | ") + c;
    sub->add_option(flag, a->variants.back().second,
                    "Variant of roundness." + key + ": " + choices + " (default " + name + ", Zheng & Hryciw's)");
  }
  biax::cli::add_force_flag(sub, &a->force);
  sub->callback([a] { run(*a); });
});

}  // namespace
