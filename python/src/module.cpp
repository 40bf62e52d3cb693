// biax._core: the thin C++ layer under `import biax` (python/biax/__init__.py turns keyword
// arguments into the TOML keys' "key=value" overrides and these columns into DataFrames).
//
// Every function takes its options as the same "key=value" strings `--set` takes, loads them
// through the library's own ConfigSchema (so every key works and every error message is the
// CLI's), releases the GIL around the library call, and returns plain columns: numpy arrays
// filled once from the library's rows. Images come in as numpy arrays wrapped by cv::Mat
// headers, without a copy (an RGB array is converted to BGR, one copy).
//
// Errors: biax::Error -> ValueError with the CLI's one-line message, or FileNotFoundError when
// the path the call was given does not exist.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bindings.h"
#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/common/run_info.h"
#include "biax/tracking/detect_config.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/link.h"
#include "biax/tracking/locate.h"
#include "biax/tracking/track.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace biax::python {

[[noreturn]] void raise_file_not_found(const std::string& message) {
  PyErr_SetString(PyExc_FileNotFoundError, message.c_str());
  throw py::error_already_set();
}

void check_exists(const std::string& path) {
  if (!fs::exists(path)) raise_file_not_found(path + ": no such file or folder");
}

Columns::Columns(std::size_t rows) : rows_(rows) {}

double* Columns::real(const std::string& name) {
  py::array_t<double> a(static_cast<py::ssize_t>(rows_));
  double* data = a.mutable_data();
  names_.push_back(name);
  arrays_.push_back(std::move(a));
  return data;
}

long long* Columns::integer(const std::string& name) {
  py::array_t<long long> a(static_cast<py::ssize_t>(rows_));
  long long* data = a.mutable_data();
  names_.push_back(name);
  arrays_.push_back(std::move(a));
  return data;
}

py::dict Columns::dict() const {
  py::dict d;
  for (std::size_t i = 0; i < names_.size(); ++i) d[py::str(names_[i])] = arrays_[i];
  return d;
}

void load_overrides(ConfigSchema& schema, const std::vector<std::string>& overrides, const std::string& config_path) {
  schema.load(config_path, overrides);
}

py::list schema_keys(const ConfigSchema& schema) {
  py::list keys;
  for (const auto& k : schema.keys()) keys.append(k->key);
  return keys;
}

// A numpy uint8 image (H, W) or (H, W, 3) as a cv::Mat header on its buffer (BGR), or converted
// from RGB into `storage`.
cv::Mat image_from_numpy(const py::array& array, bool rgb, cv::Mat& storage) {
  if (array.dtype().kind() != 'u' || array.itemsize() != 1)
    throw Error("image: expected an 8-bit unsigned (uint8) array, got dtype " + std::string(py::str(array.dtype())));
  const bool grey = array.ndim() == 2;
  if (!(grey || (array.ndim() == 3 && array.shape(2) == 3)))
    throw Error("image: expected a grey (H, W) or colour (H, W, 3) array, got " + std::to_string(array.ndim()) +
                " dimensions" + (array.ndim() == 3 ? " with " + std::to_string(array.shape(2)) + " channels" : ""));
  py::array c = py::array::ensure(array, py::array::c_style);  // a view when already contiguous
  if (!(array.flags() & py::array::c_style))
    throw Error("image: expected a C-contiguous array (np.ascontiguousarray(image) makes one)");
  const int rows = static_cast<int>(array.shape(0)), cols = static_cast<int>(array.shape(1));
  cv::Mat view(rows, cols, grey ? CV_8UC1 : CV_8UC3, const_cast<void*>(c.data()));
  if (grey || !rgb) return view;
  cv::cvtColor(view, storage, cv::COLOR_RGB2BGR);
  return storage;
}

py::array image_to_numpy(const cv::Mat& bgr, bool rgb) {
  cv::Mat out;
  if (bgr.channels() == 3 && rgb) cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
  else out = bgr.isContinuous() ? bgr : bgr.clone();
  // The array owns a reference to the cv::Mat's buffer: no copy.
  auto* keep = new cv::Mat(out);
  py::capsule owner(keep, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape{out.rows, out.cols};
  if (out.channels() > 1) shape.push_back(out.channels());
  return py::array(py::dtype::of<std::uint8_t>(), shape, keep->data, owner);
}

py::dict feature_columns(const std::vector<tracking::Feature>& features) {
  Columns c(features.size());
  auto* frame = c.integer("frame");
  auto* x = c.real("x");
  auto* y = c.real("y");
  auto* r = c.real("r");
  auto* size = c.integer("size");
  auto* residual = c.real("edge_residual");
  auto* angle = c.real("angle");
  auto* confidence = c.real("dot_confidence");
  for (std::size_t i = 0; i < features.size(); ++i) {
    const auto& f = features[i];
    frame[i] = f.frame, x[i] = f.x, y[i] = f.y, r[i] = f.r, size[i] = f.size;
    residual[i] = f.edge_residual, angle[i] = f.angle, confidence[i] = f.dot_confidence;
  }
  return c.dict();
}

py::dict state_columns(const std::vector<ParticleState>& states) {
  Columns c(states.size());
  auto* frame = c.integer("frame");
  auto* particle = c.integer("particle");
  auto* x = c.real("x");
  auto* y = c.real("y");
  auto* angle = c.real("angle");
  auto* corners = c.integer("corners");
  auto* inscribed = c.real("inscribed_radius");
  auto* size = c.integer("size");
  auto* contacts = c.integer("contacts");
  for (std::size_t i = 0; i < states.size(); ++i) {
    const auto& s = states[i];
    frame[i] = s.frame, particle[i] = s.particle, x[i] = s.x, y[i] = s.y, angle[i] = s.angle;
    corners[i] = s.corners, inscribed[i] = s.inscribed_radius, size[i] = s.size, contacts[i] = s.contacts;
  }
  return c.dict();
}

namespace {

py::list detect_keys() {
  ConfigSchema schema;
  tracking::DetectOptions detect;
  tracking::DotOptions dots;
  tracking::bind_detect_config(schema, detect, dots);
  return schema_keys(schema);
}

py::dict locate(const py::array& image, long long frame, const std::vector<std::string>& overrides, bool rgb) {
  ConfigSchema schema;
  tracking::DetectOptions detect;
  tracking::DotOptions dots;
  tracking::bind_detect_config(schema, detect, dots);
  load_overrides(schema, overrides);
  detect.validate();
  dots.validate();
  cv::Mat storage;
  const cv::Mat frame_image = image_from_numpy(image, rgb, storage);
  std::vector<tracking::Feature> features;
  {
    py::gil_scoped_release release;
    const tracking::StickerGeometry g = tracking::resolve_detect_geometry(detect, {frame_image});
    features = tracking::locate_stickers(frame_image, frame, g, detect, dots);
  }
  return feature_columns(features);
}

// The link.* keys of `biax track` (one definition: bind_track_config), without the automatic
// search range of the tracker (a feature table has no sticker radius).
py::list link_keys() {
  ConfigSchema schema;
  tracking::TrackOptions options;
  tracking::bind_track_config(schema, options);
  py::list keys;
  for (const auto& k : schema.keys())
    if (k->key.rfind("link.", 0) == 0 && k->key != "link.search_range_factor" && k->key != "link.search_range_px" &&
        k->key != "link.memory")
      keys.append(k->key);
  return keys;
}

// search_range and memory are set as `biax link --search-range --memory` sets them (and checked
// with its messages); the other link.* keys go through the schema.
py::tuple link_features(py::array_t<long long, py::array::forcecast> frame, py::array_t<double, py::array::forcecast> x,
                        py::array_t<double, py::array::forcecast> y, double search_range, int memory,
                        const std::vector<std::string>& overrides) {
  ConfigSchema schema;
  tracking::TrackOptions track;
  tracking::bind_track_config(schema, track);
  for (const auto& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (key.rfind("link.", 0) != 0 || key == "link.search_range_factor" || key == "link.search_range_px" ||
        key == "link.memory")
      throw Error("--set: key '" + key + "': unknown (biax.link takes search_range, memory and the link.* keys: " +
                  std::string(py::str(py::str(", ").attr("join")(link_keys()))) + ")");
  }
  load_overrides(schema, overrides);
  tracking::LinkOptions options = track.link;
  options.search_range_px = search_range;
  options.memory = memory;
  options.validate("biax link");
  const auto n = static_cast<std::size_t>(frame.size());
  if (static_cast<std::size_t>(x.size()) != n || static_cast<std::size_t>(y.size()) != n)
    throw Error("features: expected columns frame, x, y of the same length");
  std::vector<tracking::LinkPoint> points(n);
  auto f = frame.unchecked<1>();
  auto xs = x.unchecked<1>();
  auto ys = y.unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    points[i] = {f(i), xs(i), ys(i)};
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
      throw Error("features: row " + std::to_string(i) + ": columns x, y: expected finite numbers");
  }
  tracking::LinkSummary summary;
  std::vector<long long> ids;
  {
    py::gil_scoped_release release;
    ids = tracking::link_positions(points, options, &summary);
  }
  py::array_t<long long> particle(static_cast<py::ssize_t>(n));
  std::copy(ids.begin(), ids.end(), particle.mutable_data());
  py::dict s;
  s["frames"] = summary.frames;
  s["points"] = summary.points;
  s["tracks"] = summary.tracks;
  s["links"] = summary.links;
  s["memory_links"] = summary.memory_links;
  s["linked_fraction"] = summary.linked_fraction();
  s["largest_subnet_tracks"] = summary.largest_subnet_tracks;
  s["seconds"] = summary.seconds;
  s["report"] = summary.brief_report();
  return py::make_tuple(particle, s);
}

py::dict read_state(const std::string& path) {
  check_exists(path);
  std::vector<ParticleState> states;
  {
    py::gil_scoped_release release;
    states = read_particle_states(path);
  }
  return state_columns(states);
}

py::array read_image(const std::string& path, bool rgb) {
  check_exists(path);
  cv::Mat bgr;
  {
    py::gil_scoped_release release;
    bgr = tracking::read_image_checked(path);
  }
  return image_to_numpy(bgr, rgb);
}

}  // namespace
}  // namespace biax::python

PYBIND11_MODULE(_core, m) {
  using namespace biax::python;
  m.doc() = "biax's C++ core; use the functions of the biax package, which wrap these.";
  m.attr("__version__") = biax::biax_version();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const biax::Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.def("detect_keys", &detect_keys);
  m.def("link_keys", &link_keys);
  m.def("locate", &locate, py::arg("image"), py::arg("frame"), py::arg("overrides"), py::arg("rgb"));
  m.def("link", &link_features, py::arg("frame"), py::arg("x"), py::arg("y"), py::arg("search_range"),
        py::arg("memory"), py::arg("overrides"));
  m.def("read_state", &read_state, py::arg("path"));
  m.def("read_image", &read_image, py::arg("path"), py::arg("rgb"));
  register_run_bindings(m);
}
