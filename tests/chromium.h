#pragma once
// The DOM of an HTML file after headless Chromium (Debian's package, installed by setup.sh) has
// loaded it and run its scripts: what the report tests read to check that every figure and map
// was laid out. `profile` names the browser profile folder (temp_dir.h: one per test process, so
// that concurrent ones do not share it; removed afterwards).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "temp_dir.h"

namespace biax::testing {

inline std::string chromium_dom(const std::filesystem::path& html, const std::string& profile) {
  const TempDir profile_dir(profile);
  const std::filesystem::path& dir = profile_dir.path();
  const std::string command = "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                              "--disable-background-networking --disable-component-update --disable-sync --user-data-dir='" +
                              dir.string() + "' --dump-dom 'file://" + std::filesystem::absolute(html).string() + "' 2>/dev/null";
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  char buffer[4096];
  while (pipe && fgets(buffer, sizeof buffer, pipe.get())) out += buffer;
  return out;
}

}  // namespace biax::testing
