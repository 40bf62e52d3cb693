#pragma once
// Shared pieces of the biax._core bindings (module.cpp: locate, link, read_state, read_image;
// run_bindings.cpp: track, simulate, render).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/config.h"
#include "biax/common/particle_state.h"
#include "biax/tracking/features.h"

namespace biax::python {

namespace py = pybind11;

// Named numpy columns of `rows` rows, filled through the returned pointers, handed to pandas
// without a further copy (python/biax/__init__.py: pd.DataFrame(dict, copy=False)).
class Columns {
 public:
  explicit Columns(std::size_t rows);
  double* real(const std::string& name);
  long long* integer(const std::string& name);
  py::dict dict() const;

 private:
  std::size_t rows_;
  std::vector<std::string> names_;
  std::vector<py::array> arrays_;
};

[[noreturn]] void raise_file_not_found(const std::string& message);
// FileNotFoundError "<path>: no such file or folder" when `path` does not exist.
void check_exists(const std::string& path);

// schema.load(config_path, overrides): the CLI's sequence (file, then --set overrides, then
// validation), with its messages.
void load_overrides(ConfigSchema& schema, const std::vector<std::string>& overrides,
                    const std::string& config_path = "");
py::list schema_keys(const ConfigSchema& schema);

cv::Mat image_from_numpy(const py::array& array, bool rgb, cv::Mat& storage);
py::array image_to_numpy(const cv::Mat& bgr, bool rgb);

py::dict feature_columns(const std::vector<tracking::Feature>& features);
py::dict state_columns(const std::vector<ParticleState>& states);

void register_run_bindings(py::module_& m);

}  // namespace biax::python
