#pragma once
#include <string>

#include "opencv_io_plugin_api.h"

namespace biax::imageio {

// The OpenCV I/O plugin, loaded once (thread-safe); nullptr with *why set when it cannot be.
// Looked for at $BIAX_OPENCV_IO_PLUGIN, beside the running executable, in ../lib/biax from it,
// in the build tree, then on the library path.
const OpenCvIoPlugin* opencv_io_plugin(std::string* why);

// opencv_io_plugin() or a biax::Error: "<name>: <what> needs ... (why)".
const OpenCvIoPlugin& require_opencv_io_plugin(const std::string& name, const std::string& what);

}  // namespace biax::imageio
