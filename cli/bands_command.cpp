// biax bands TABLE --out DIR: local strains between two states (Delaunay triangulation of the
// centres), shear-band membership (docs/physics.md "Definitions": eps_d above 0.05) and how much more the band's
// particles rotate. TABLE is a particle state file (`biax simulate`'s frames/states.csv) or a
// trajectory table (`biax track`'s trajectories.csv).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/analysis/local_strain.h"
#include "biax/analysis/state_pairs.h"
#include "biax/analysis/strain_map.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/run_info.h"
#include "biax/imageio/image_io.h"
#include "command.h"

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct BandsArgs {
  std::string table, loads, out;
  bool force = false;
  long long from = -1, to = -1;
  double from_eps_s = kNaN, to_eps_s = kNaN;
  biax::analysis::LocalStrainOptions options;
};

struct RotationMeans {
  double in_band = kNaN, outside = kNaN;
  int in_band_count = 0, outside_count = 0;
};

RotationMeans rotation_means(const biax::analysis::MatchedStates& m, const biax::analysis::LocalStrainResult& r) {
  RotationMeans out;
  double sum_in = 0, sum_out = 0;
  for (std::size_t i = 0; i < r.particles.size(); ++i) {
    const double turn = m.rotation_deg[i];
    if (!std::isfinite(turn) || !std::isfinite(r.particles[i].eps_s)) continue;
    if (r.particles[i].in_band)
      sum_in += std::abs(turn), ++out.in_band_count;
    else
      sum_out += std::abs(turn), ++out.outside_count;
  }
  if (out.in_band_count) out.in_band = sum_in / out.in_band_count;
  if (out.outside_count) out.outside = sum_out / out.outside_count;
  return out;
}

// Contacts of the band's particles and the rest at the second state, when the table has them
// (a DEM state file's `contacts` column): mean contacts and Z^m = (sum - N1) / (N - N0 - N1).
struct ContactMeans {
  bool known = false;
  double mean_in_band = kNaN, mean_outside = kNaN, z_m_in_band = kNaN, z_m_outside = kNaN;
};

ContactMeans contact_means(const biax::CsvTable& table, long long frame, const biax::analysis::LocalStrainResult& r) {
  ContactMeans out;
  const auto c_contacts = table.find_column("contacts");
  if (!c_contacts) return out;
  const std::size_t c_frame = table.column("frame"), c_particle = table.column("particle");
  std::map<long long, long long> contacts;
  for (std::size_t i = 0; i < table.size(); ++i)
    if (table.integer(i, c_frame) == frame) contacts[table.integer(i, c_particle)] = table.integer(i, *c_contacts);
  long long sum[2] = {0, 0};
  int n[2] = {0, 0}, zero[2] = {0, 0}, one[2] = {0, 0};
  for (const auto& p : r.particles) {
    if (!std::isfinite(p.eps_s)) continue;
    const auto it = contacts.find(p.particle);
    if (it == contacts.end()) continue;
    const int k = p.in_band ? 0 : 1;
    sum[k] += it->second, ++n[k], zero[k] += it->second == 0, one[k] += it->second == 1;
  }
  out.known = true;
  const auto z = [&](int k) { return n[k] - zero[k] - one[k] > 0 ? double(sum[k] - one[k]) / (n[k] - zero[k] - one[k]) : kNaN; };
  if (n[0]) out.mean_in_band = double(sum[0]) / n[0], out.z_m_in_band = z(0);
  if (n[1]) out.mean_outside = double(sum[1]) / n[1], out.z_m_outside = z(1);
  return out;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The two frames compared: --from/--to, the frames nearest --from-eps-s/--to-eps-s in the load
// log (default 24 % and 30 %), or the table's first and last; refused when they are the same.
std::pair<long long, long long> frames_compared(const BandsArgs& a, const std::vector<long long>& frames,
                                                const std::optional<biax::CsvTable>& loads) {
  const bool by_frame = a.from >= 0 || a.to >= 0;
  long long from = frames.front(), to = frames.back();
  if (by_frame) {
    from = a.from, to = a.to;
  } else if (loads) {
    // docs/physics.md: two states near the end of shear, e.g. eps_s = 24 % and 30 %.
    const double e0 = std::isnan(a.from_eps_s) ? 0.24 : a.from_eps_s, e1 = std::isnan(a.to_eps_s) ? 0.30 : a.to_eps_s;
    from = biax::analysis::frame_nearest_strain(*loads, frames, e0);
    to = biax::analysis::frame_nearest_strain(*loads, frames, e1);
  }
  if (from == to) {
    std::string why = "biax bands: expected two different frames, both are " + std::to_string(from);
    if (!by_frame && loads) why += " (the frames nearest the two eps_s in " + a.loads + "; give --from/--to or other --from-eps-s/--to-eps-s)";
    throw biax::Error(why);
  }
  return {from, to};
}

// Mean, median and 90th percentile of the particles' local eps_s (NaN without any).
struct LocalStrainStats {
  double mean = kNaN, median = kNaN, p90 = kNaN;
};
LocalStrainStats local_strain_stats(const biax::analysis::LocalStrainResult& strains) {
  std::vector<double> local;
  for (const auto& p : strains.particles)
    if (std::isfinite(p.eps_s)) local.push_back(p.eps_s);
  LocalStrainStats s;
  if (local.empty()) return s;
  s.mean = 0;
  for (double v : local) s.mean += v;
  s.mean /= static_cast<double>(local.size());
  std::sort(local.begin(), local.end());
  s.median = local[local.size() / 2];
  s.p90 = local[std::min(local.size() - 1, static_cast<std::size_t>(0.9 * local.size()))];
  return s;
}

// A frame's eps_s in the load log (its frame and eps_s columns are checked here, before any
// output); NaN without a log or the frame.
double strain_of(const std::optional<biax::CsvTable>& loads, long long f) {
  if (!loads) return kNaN;
  const std::size_t fc = loads->column("frame"), ec = loads->column("eps_s");
  for (std::size_t i = 0; i < loads->size(); ++i)
    if (loads->integer(i, fc) == f) return loads->number(i, ec);
  return kNaN;
}

// Everything bands computed, for its outputs.
struct BandsResult {
  long long from = 0, to = 0;
  double eps_s_from = kNaN, eps_s_to = kNaN;
  biax::analysis::MatchedStates states;
  biax::analysis::LocalStrainResult strains;
  RotationMeans turn;
  ContactMeans contacts;
  LocalStrainStats local;
};

void write_bands_csv(const std::filesystem::path& out, const BandsResult& r) {
  biax::CsvWriter w(out / "bands.csv", {"particle", "x", "y", "eps_s", "eps_d", "eps_v", "triangles", "in_band", "rotation_deg"});
  for (std::size_t i = 0; i < r.strains.particles.size(); ++i) {
    const auto& p = r.strains.particles[i];
    w << p.particle << p.x << p.y << p.eps_s << p.eps_d << p.eps_v << p.triangles << (p.in_band ? 1 : 0) << r.states.rotation_deg[i];
    w.end_row();
  }
  w.commit();
}

nlohmann::json bands_summary(const BandsArgs& a, const BandsResult& r) {
  const auto& states = r.states;
  const auto& strains = r.strains;
  nlohmann::json j;
  j["input"] = {{"table", a.table}, {"kind", states.kind}, {"unit", states.unit}, {"loads", a.loads}};
  j["frames"] = {{"from", r.from}, {"to", r.to}, {"eps_s_from", number_or_null(r.eps_s_from)}, {"eps_s_to", number_or_null(r.eps_s_to)}};
  j["configuration"] = {{"threshold", a.options.band_threshold},
                        {"max_edge_factor", a.options.max_edge_factor},
                        {"min_triangle_quality", a.options.min_triangle_quality}};
  j["particles"] = {{"paired", strains.particles.size()},
                    {"only_in_one_frame", states.only_in_one},
                    {"without_triangle", strains.particles_without_triangle},
                    {"in_band", strains.particles_in_band},
                    {"band_fraction", strains.band_fraction()}};
  j["triangles"] = {{"used", strains.triangles_used}, {"dropped", strains.triangles_dropped}, {"median_edge", strains.median_edge}};
  // The sample's own increment, for scale: a uniform deformation gives every particle about it
  // (eps_d about half of it), so a threshold below that puts most of the sample in the band.
  j["eps_s_increment"] = number_or_null(r.eps_s_to - r.eps_s_from);
  j["local_eps_s"] = {{"mean", number_or_null(r.local.mean)}, {"median", number_or_null(r.local.median)}, {"p90", number_or_null(r.local.p90)}};
  j["rotation_deg"] = {{"known", states.has_rotation},
                       {"mean_abs_in_band", number_or_null(r.turn.in_band)},
                       {"mean_abs_outside", number_or_null(r.turn.outside)},
                       {"ratio_in_band_to_outside", number_or_null(r.turn.in_band / r.turn.outside)}};
  j["contacts"] = {{"known", r.contacts.known},
                    {"frame", r.to},
                    {"mean_in_band", number_or_null(r.contacts.mean_in_band)},
                    {"mean_outside", number_or_null(r.contacts.mean_outside)},
                    {"z_m_in_band", number_or_null(r.contacts.z_m_in_band)},
                    {"z_m_outside", number_or_null(r.contacts.z_m_outside)}};
  j["run"] = biax::run_metadata();
  return j;
}

void print_bands_line(const BandsArgs& a, const BandsResult& r) {
  std::printf("frames %lld -> %lld: %zu particles, %d in the band (%.1f %%, eps_d > %g), mean local eps_s %.4f",
              r.from, r.to, r.strains.particles.size(), r.strains.particles_in_band, 100 * r.strains.band_fraction(),
              a.options.band_threshold, r.local.mean);
  if (std::isfinite(r.turn.in_band) && std::isfinite(r.turn.outside))
    std::printf("; mean |rotation| %.2f deg in the band, %.2f deg outside", r.turn.in_band, r.turn.outside);
  if (r.contacts.known) {
    // Z^m is undefined where no particle has two contacts or more (a band of rattlers, a tiny sample).
    const auto z = [](double v) {
      char b[32];
      std::snprintf(b, sizeof b, "%.2f", v);
      return std::isfinite(v) ? std::string(b) : std::string("undefined (no particle with 2+ contacts)");
    };
    std::printf("; Z^m %s in the band, %s outside", z(r.contacts.z_m_in_band).c_str(), z(r.contacts.z_m_outside).c_str());
  }
  std::printf("\nwrote %s/{bands.csv, strain_map.png, summary.json}\n", a.out.c_str());
}

void run(BandsArgs& a) {
  a.options.validate("biax bands");
  const bool by_frame = a.from >= 0 || a.to >= 0, by_strain = !std::isnan(a.from_eps_s) || !std::isnan(a.to_eps_s);
  if (by_frame && by_strain) throw biax::Error("biax bands: --from/--to and --from-eps-s/--to-eps-s: expected one pair, not both");
  if (by_frame && (a.from < 0 || a.to < 0)) throw biax::Error("biax bands: --from and --to: expected both frame numbers");
  if (by_strain && a.loads.empty()) throw biax::Error("biax bands: --loads: expected a load log (frame, eps_s) to pick frames by strain");

  const biax::CsvTable table = biax::read_csv(a.table);
  const std::vector<long long> frames = biax::analysis::table_frames(table);
  if (frames.empty()) throw biax::Error(a.table + ": expected rows of two frames, the table is empty");
  std::optional<biax::CsvTable> loads;
  if (!a.loads.empty()) loads = biax::read_csv(a.loads);
  BandsResult r;
  std::tie(r.from, r.to) = frames_compared(a, frames, loads);
  r.states = biax::analysis::match_states(table, r.from, r.to);
  r.strains = biax::analysis::local_strains(r.states.ids, r.states.before, r.states.after, a.options);
  r.turn = rotation_means(r.states, r.strains);
  r.contacts = contact_means(table, r.to, r.strains);
  r.local = local_strain_stats(r.strains);
  r.eps_s_from = strain_of(loads, r.from), r.eps_s_to = strain_of(loads, r.to);
  biax::imageio::EncodeOptions encode;
  encode.png_compression = 1;
  const std::vector<unsigned char> png =
      biax::imageio::encode(biax::analysis::draw_strain_map(r.states, r.strains, a.options), ".png", encode);

  // Outputs only after every input was read, the strains computed and the map drawn.
  const std::filesystem::path out(a.out);
  const auto folder = biax::cli::take_output_folder(a.out, "bands", a.force);
  write_bands_csv(out, r);
  biax::write_file_atomic(out / "strain_map.png", std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), true);
  biax::write_file_atomic(out / "summary.json", bands_summary(a, r).dump(2) + "\n");
  folder->commit();
  print_bands_line(a, r);
}

biax::cli::CommandRegistration reg(45, [](CLI::App& app) {
  auto a = std::make_shared<BandsArgs>();
  auto* sub = app.add_subcommand(
      "bands",
      "Shear bands between two states: local nominal strains from a Delaunay triangulation of the "
      "particle centres, each particle in the band when its deviatoric invariant eps_d = eps_s / 2 exceeds the threshold (docs/physics.md), "
      "and the band's rotations against the rest. Writes bands.csv, strain_map.png and summary.json");
  sub->add_option("TABLE", a->table,
                  "A particle state file (biax simulate's frames/states.csv: x, y [m], angle [rad]) or a "
                  "trajectory table (biax track's trajectories.csv: x, y [px], theta [deg])")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", a->out, "Output folder (created)")->required();
  sub->add_option("--from", a->from, "First frame (default: the table's first, or by strain with --loads)");
  sub->add_option("--to", a->to, "Second frame (default: the table's last, or by strain with --loads)");
  sub->add_option("--loads", a->loads, "Load log (frame, eps_s, ...) to pick the frames nearest --from-eps-s/--to-eps-s (default 0.24 and 0.30)")
      ->check(CLI::ExistingFile);
  sub->add_option("--from-eps-s", a->from_eps_s, "Deviatoric strain of the first state [-] (with --loads; default 0.24)");
  sub->add_option("--to-eps-s", a->to_eps_s, "Deviatoric strain of the second state [-] (with --loads; default 0.30)");
  sub->add_option("--threshold", a->options.band_threshold, "Local eps_d (= eps_s / 2, docs/physics.md) above which a particle is in the band [-] (default 0.05)");
  sub->add_option("--max-edge-factor", a->options.max_edge_factor,
                  "Drop triangles with an edge longer than this x the median Delaunay edge [-] (default 2.5)");
  sub->add_option("--min-quality", a->options.min_triangle_quality,
                  "Drop triangles of lower quality 4 sqrt(3) area / sum of squared edges [-] (default 0.25)");
  biax::cli::add_force_flag(sub, &a->force);
  sub->callback([a] { run(*a); });
});

}  // namespace
