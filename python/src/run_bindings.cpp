// biax._core's long runs: track (frames -> trajectories, rotations), simulate (the biaxial test),
// and the history reader. Both runs release the GIL; a progress callback re-acquires it at most
// every kCallbackInterval to check for Ctrl-C (PyErr_CheckSignals) and call the user's callable;
// a pending KeyboardInterrupt (or the callable's exception) is thrown through the library as
// py::error_already_set, which stops the run at that chunk and reaches Python unchanged.
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <mutex>

#include "bindings.h"
#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"
#include "biax/biaxial/simulate.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "biax/imageio/image_io.h"
#include "biax/synthetic/render_config.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/kinematics.h"
#include "biax/tracking/track.h"

namespace fs = std::filesystem;

namespace biax::python {
namespace {

// The CLI's rule for output folders (common/output_folder.h): another command's folder, or an
// unmarked one holding a biax run, is refused unless `force`. The message names the keyword
// argument, not the CLI's option.
OutputFolderClaim claim_folder(const std::string& out, const std::string& command, bool force) {
  try {
    return claim_output_folder(out, command, force, "out");
  } catch (const Error& e) {
    std::string m = e.what();
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"add --force", "pass force=True"}, {"--force", "force=True"}})
      for (std::size_t at = m.find(from); at != std::string::npos; at = m.find(from, at + to.size())) m.replace(at, from.size(), to);
    throw Error(m);
  }
}

// The folder for a call that replaces its command's outputs, as the CLI takes it: claimed,
// marked, locked against another biax writing it for the call's length, and emptied of the same
// command's earlier outputs (nothing of an old run stays beside the new one).
std::unique_ptr<OutputFolderLock> take_folder(const std::string& out, const std::string& command, bool force) {
  const OutputFolderClaim claim = claim_folder(out, command, force);
  mark_output_folder(out, command);
  auto lock = std::make_unique<OutputFolderLock>(out);
  if (claim.previous_command == command) remove_outputs(out);
  return lock;
}

constexpr std::chrono::milliseconds kCallbackInterval{100};

// The GIL-side half of a run's progress: throttled, then PyErr_CheckSignals and the callable.
class ProgressRelay {
 public:
  explicit ProgressRelay(py::object callable) : callable_(std::move(callable)) {}
  // Called without the GIL from the running thread. The throttle never drops a phase's first
  // report nor its end (done >= total): a caller always sees every phase begin and finish,
  // however fast the machine runs it.
  void operator()(const std::string& phase, double done, double total) {
    const auto now = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const bool boundary = phase != phase_ || (total > 0 && done >= total);
      if (!boundary && now - last_ < kCallbackInterval) return;
      last_ = now;
      phase_ = phase;
    }
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!callable_.is_none()) callable_(phase, done, total);
  }

 private:
  py::object callable_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
  std::string phase_;
};

py::dict history_columns_of(const std::vector<biaxial::HistoryRow>& rows) {
  Columns c(rows.size());
  long long* step = c.integer("step");
  for (std::size_t i = 0; i < rows.size(); ++i) step[i] = rows[i].step;
  for (const auto& column : biaxial::history_numeric_columns()) {
    double* v = c.real(column.name);
    for (std::size_t i = 0; i < rows.size(); ++i) v[i] = rows[i].*column.member;
  }
  return c.dict();
}

py::dict read_history(const std::string& path) {
  check_exists(path);
  std::vector<biaxial::HistoryRow> rows;
  {
    py::gil_scoped_release release;
    rows = biaxial::read_history(path);
  }
  return history_columns_of(rows);
}

py::list simulate_keys() {
  biaxial::BiaxialConfig config;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, config);
  return schema_keys(schema);
}

// Runs the biaxial test into `out`; returns (stopped_early, brief report). The caller reads
// history.csv and summary.json from `out`, the files the CLI writes.
py::tuple simulate(const std::string& config_path, const std::vector<std::string>& overrides, const std::string& out,
                   bool resume, double stop_at, py::object progress, bool force) {
  if (!config_path.empty()) check_exists(config_path);
  std::unique_ptr<OutputFolderLock> lock;
  if (resume) {
    const std::string made_by = output_folder_command(out);
    if (!made_by.empty() && made_by != "simulate")
      throw Error(out + ": resume: expected a run folder of `biax simulate`, it holds the outputs of `biax " + made_by + "`");
    lock = std::make_unique<OutputFolderLock>(out);
  } else {
    // As the CLI: the folder is refused or marked only once the configuration is known good.
    (void)biaxial::load_biaxial_config(config_path, overrides);
    lock = take_folder(out, "simulate", force);
  }
  biaxial::SimulateRequest request;
  request.config_path = config_path;
  request.overrides = overrides;
  request.out_dir = out;
  request.resume = resume;
  request.stop_at_eps_s = stop_at;
  request.progress_bar = false;
  ProgressRelay relay(std::move(progress));
  request.on_progress = [&relay](const std::string& phase, double done, double total) { relay(phase, done, total); };
  biaxial::SimulateOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = biaxial::simulate(request);
  }
  return py::make_tuple(outcome.summary.stopped_early, outcome.summary.brief_report());
}

py::list track_keys() {
  tracking::TrackOptions options;
  ConfigSchema schema;
  tracking::bind_track_config(schema, options);
  return schema_keys(schema);
}

py::dict trajectory_columns(const std::vector<tracking::TrackedFeature>& rows) {
  Columns c(rows.size());
  auto* frame = c.integer("frame");
  auto* particle = c.integer("particle");
  auto* x = c.real("x");
  auto* y = c.real("y");
  auto* r = c.real("r");
  auto* size = c.integer("size");
  auto* angle = c.real("angle");
  auto* theta = c.real("theta");
  auto* residual = c.real("edge_residual");
  auto* confidence = c.real("dot_confidence");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& t = rows[i];
    const auto& f = t.feature;
    frame[i] = f.frame, particle[i] = t.particle, x[i] = f.x, y[i] = f.y, r[i] = f.r, size[i] = f.size;
    angle[i] = f.angle, theta[i] = t.theta, residual[i] = f.edge_residual, confidence[i] = f.dot_confidence;
  }
  return c.dict();
}

// The columns of rotation.csv: the per-frame kinematics, then the load log's columns joined by
// frame (NaN where the log has no such frame), as write_rotation_csv writes them.
py::dict rotation_columns(const std::vector<tracking::FrameKinematics>& k, const tracking::LoadLog* loads) {
  Columns c(k.size());
  auto* frame = c.integer("frame");
  auto* features = c.integer("features");
  auto* tracked = c.integer("tracked");
  auto* tracked_small = c.integer("tracked_small");
  auto* tracked_big = c.integer("tracked_big");
  auto* r_m = c.real("r_m");
  auto* r_m_small = c.real("r_m_small");
  auto* r_m_big = c.real("r_m_big");
  auto* ratio = c.real("rotation_ratio");
  for (std::size_t i = 0; i < k.size(); ++i) {
    frame[i] = k[i].frame, features[i] = k[i].features, tracked[i] = k[i].tracked;
    tracked_small[i] = k[i].tracked_small, tracked_big[i] = k[i].tracked_big;
    r_m[i] = k[i].r_m_deg, r_m_small[i] = k[i].r_m_small_deg, r_m_big[i] = k[i].r_m_big_deg;
    ratio[i] = k[i].rotation_ratio;
  }
  if (loads) {
    for (std::size_t j = 0; j < loads->columns.size(); ++j) {
      double* v = c.real(loads->columns[j]);
      for (std::size_t i = 0; i < k.size(); ++i) {
        const long long row = loads->find(k[i].frame);
        v[i] = row < 0 ? tracking::kNaN : loads->values[static_cast<std::size_t>(row)][j];
      }
    }
  }
  return c.dict();
}

// Writes numpy frames as lossless PNGs frame_<number>.png into `dir` (an existing empty
// folder), the form FrameSource reads; returns nothing. PNG level 1: fast, exact.
void write_frames(const py::list& images, const std::vector<long long>& numbers, const std::string& dir, bool rgb) {
  if (numbers.size() != images.size()) throw Error("frame_numbers: expected one number per frame");
  for (std::size_t i = 0; i < images.size(); ++i) {
    cv::Mat storage;
    const cv::Mat image = image_from_numpy(images[i].cast<py::array>(), rgb, storage);
    char name[64];
    std::snprintf(name, sizeof name, "frame_%08lld.png", numbers[i]);
    py::gil_scoped_release release;
    imageio::write_image_atomic(fs::path(dir) / name, image, imageio::fast_encode_options());
  }
}

// Tracks the frames of `spec` (folder, glob, video); returns (features, trajectories, rotation
// columns, summary JSON text). With `out`, also writes the CLI's outputs there.
py::tuple track(const std::string& spec, const std::vector<std::string>& overrides, const std::string& out,
                py::object progress, bool force) {
  ConfigSchema schema;
  tracking::TrackOptions options;
  tracking::bind_track_config(schema, options);
  load_overrides(schema, overrides);
  options.validate("biax track");
  const bool glob = spec.find_first_of("*?[") != std::string::npos;
  if (!glob) check_exists(spec);
  if (!options.loads_csv.empty()) check_exists(options.loads_csv);
  if (out.empty()) options.write_overlays = false;
  if (!out.empty()) (void)claim_folder(out, "track", force);  // refused before the run; taken when written
  ProgressRelay relay(std::move(progress));
  std::mutex relay_mutex;  // the tracker reports from its worker threads
  tracking::TrackResult result;
  tracking::LoadLog loads;
  {
    py::gil_scoped_release release;
    tracking::FrameSource source(spec);
    const auto on_frame = [&](std::size_t done, std::size_t total) {
      std::lock_guard<std::mutex> lock(relay_mutex);
      relay("track", static_cast<double>(done), static_cast<double>(total));
    };
    result = tracking::track_frames(source, options, on_frame);
    if (!options.loads_csv.empty()) loads = tracking::read_load_log(options.loads_csv);
    if (!out.empty()) {
      const auto lock = take_folder(out, "track", force);
      tracking::write_track_outputs(out, result, options, schema.to_toml());
    }
  }
  return py::make_tuple(feature_columns(result.features), trajectory_columns(result.trajectories),
                        rotation_columns(result.kinematics, options.loads_csv.empty() ? nullptr : &loads),
                        result.summary.to_json().dump());
}

py::list render_keys() {
  synthetic::RenderSettings settings;
  ConfigSchema schema;
  synthetic::bind_render_config(schema, settings);
  return schema_keys(schema);
}

// Renders state columns (frame, particle, x, y, angle, corners, inscribed_radius, size) into
// `out` as `biax render --states` does (frame_<n>.png|jpg, groundtruth.csv); returns the camera.
py::dict render(py::array_t<long long, py::array::forcecast> frame, py::array_t<long long, py::array::forcecast> particle,
                py::array_t<double, py::array::forcecast> x, py::array_t<double, py::array::forcecast> y,
                py::array_t<double, py::array::forcecast> angle, py::array_t<long long, py::array::forcecast> corners,
                py::array_t<double, py::array::forcecast> inscribed, py::array_t<long long, py::array::forcecast> size,
                const std::vector<std::string>& overrides, const std::string& out, bool force) {
  ConfigSchema schema;
  synthetic::RenderSettings settings;
  synthetic::bind_render_config(schema, settings);
  load_overrides(schema, overrides);
  settings.render.seed = static_cast<std::uint64_t>(settings.seed);
  settings.render.validate();
  const auto n = static_cast<std::size_t>(frame.size());
  if (static_cast<std::size_t>(particle.size()) != n || static_cast<std::size_t>(x.size()) != n ||
      static_cast<std::size_t>(y.size()) != n || static_cast<std::size_t>(angle.size()) != n ||
      static_cast<std::size_t>(corners.size()) != n || static_cast<std::size_t>(inscribed.size()) != n ||
      static_cast<std::size_t>(size.size()) != n)
    throw Error("states: expected columns of the same length");
  std::vector<ParticleState> states(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& s = states[i];
    s.frame = frame.at(i), s.particle = particle.at(i), s.x = x.at(i), s.y = y.at(i), s.angle = angle.at(i);
    s.corners = static_cast<int>(corners.at(i)), s.inscribed_radius = inscribed.at(i), s.size = static_cast<int>(size.at(i));
    if (!(s.inscribed_radius > 0) || !std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.angle) ||
        (s.corners != 0 && s.corners < 3))
      throw Error("states: row " + std::to_string(i) +
                  ": expected finite x, y, angle, inscribed_radius > 0 and corners 0 or >= 3");
  }
  camera::CameraModel cam;
  {
    py::gil_scoped_release release;
    cam = synthetic::fit_camera(settings, states);
    const auto lock = take_folder(out, "render", force);
    synthetic::render_sequence(states, cam, settings.render, out);
  }
  py::dict d;
  d["width_px"] = cam.width_px;
  d["height_px"] = cam.height_px;
  d["px_per_m"] = cam.px_per_m;
  d["left_m"] = cam.left_m;
  d["top_m"] = cam.top_m;
  return d;
}

}  // namespace

void register_run_bindings(py::module_& m) {
  m.def("simulate_keys", &simulate_keys);
  m.def("simulate", &simulate, py::arg("config_path"), py::arg("overrides"), py::arg("out"), py::arg("resume"),
        py::arg("stop_at"), py::arg("progress"), py::arg("force") = false);
  m.def("read_history", &read_history, py::arg("path"));
  m.def("track_keys", &track_keys);
  m.def("track", &track, py::arg("spec"), py::arg("overrides"), py::arg("out"), py::arg("progress"), py::arg("force") = false);
  m.def("render_keys", &render_keys);
  m.def("render", &render, py::arg("frame"), py::arg("particle"), py::arg("x"), py::arg("y"), py::arg("angle"),
        py::arg("corners"), py::arg("inscribed_radius"), py::arg("size"), py::arg("overrides"), py::arg("out"),
        py::arg("force") = false);
  m.def("write_frames", &write_frames, py::arg("images"), py::arg("frame_numbers"), py::arg("dir"), py::arg("rgb"));
}

}  // namespace biax::python
