#include "plugin_loader.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

#include "biax/common/error.h"

namespace biax::imageio {
namespace {

constexpr const char* kPluginFile = "libbiax_opencv_io.so";

struct Loaded {
  const OpenCvIoPlugin* plugin = nullptr;
  std::string why;
};

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

Loaded load() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("BIAX_OPENCV_IO_PLUGIN"); env && *env) candidates.emplace_back(env);
  const auto dir = executable_dir();
  if (!dir.empty()) {
    candidates.push_back((dir / kPluginFile).string());
    candidates.push_back((dir / ".." / "lib" / "biax" / kPluginFile).string());
  }
#ifdef BIAX_PLUGIN_BUILD_DIR
  candidates.push_back(std::string(BIAX_PLUGIN_BUILD_DIR) + "/" + kPluginFile);
#endif
  candidates.emplace_back(kPluginFile);  // LD_LIBRARY_PATH and the system paths
  Loaded result;
  std::string tried;
  for (const auto& path : candidates) {
    if (path.find('/') != std::string::npos && !std::filesystem::exists(path)) continue;
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      tried += (tried.empty() ? "" : "; ") + std::string(::dlerror());
      continue;
    }
    auto entry = reinterpret_cast<const OpenCvIoPlugin* (*)()>(::dlsym(handle, "biax_opencv_io_plugin"));
    const OpenCvIoPlugin* plugin = entry ? entry() : nullptr;
    if (!plugin || plugin->abi_version != OpenCvIoPlugin::kAbiVersion) {
      tried += (tried.empty() ? "" : "; ") + path + " is not a matching biax plugin";
      ::dlclose(handle);
      continue;
    }
    result.plugin = plugin;  // kept loaded for the life of the process
    return result;
  }
  result.why = std::string(kPluginFile) + " not found beside the executable or on the library path" +
               (tried.empty() ? "" : " (" + tried + ")");
  return result;
}

}  // namespace

const OpenCvIoPlugin* opencv_io_plugin(std::string* why) {
  static std::once_flag once;
  static Loaded loaded;
  std::call_once(once, [] { loaded = load(); });
  if (!loaded.plugin && why) *why = loaded.why;
  return loaded.plugin;
}

const OpenCvIoPlugin& require_opencv_io_plugin(const std::string& name, const std::string& what) {
  std::string why;
  const OpenCvIoPlugin* plugin = opencv_io_plugin(&why);
  if (!plugin) throw Error(name + ": " + what + " needs OpenCV's codecs from the plugin " + why);
  return *plugin;
}

}  // namespace biax::imageio
