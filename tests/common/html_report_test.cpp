// The HTML report is opened in headless Chromium (Debian's package, installed by setup.sh) and
// must lay out every figure it announces.
#include "biax/common/html_report.h"

#include <gtest/gtest.h>

#include "../temp_dir.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <regex>

#include "biax/common/figure.h"
#include "../chromium.h"

namespace biax {
namespace {

namespace fs = std::filesystem;

TEST(HtmlReport, EscapesText) { EXPECT_EQ(html_escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;"); }

TEST(HtmlReport, RendersEveryFigureInChromium) {
  if (std::system("command -v chromium >/dev/null 2>&1") != 0) GTEST_SKIP() << "chromium not installed (setup.sh installs it)";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot not installed (setup.sh installs it)";
  const biax::testing::TempDir tmp("report");  // removed when the test ends
  const fs::path& dir = tmp.path();
  HtmlReport report("Calibration report (test)");
  report.paragraph("G = 2.6e10 +/- 1e9 Pa <unescaped?>");
  report.table({"metric", "value", "pass"}, {{"q/p", "0.41", "yes"}, {"eps_v", "0.02", "no"}}, {"pass", "fail"});
  for (int k = 0; k < 3; ++k) {
    PlotSpec spec;
    spec.title = "curve " + std::to_string(k);
    spec.xlabel = "eps_s";
    spec.ylabel = "q/p";
    PlotSeries s;
    s.title = "series";
    for (int i = 0; i <= 20; ++i) {
      s.x.push_back(i * 0.015);
      s.y.push_back(0.4 * (1 - std::exp(-i / (3.0 + k))));
    }
    spec.series.push_back(s);
    const FigureFiles files = write_figure(dir, "fig" + std::to_string(k), spec);
    ASSERT_TRUE(files.rendered);
    report.figure(files.svg, "figure " + std::to_string(k));
  }
  report.write(dir / "report.html");
  const std::string dom = testing::chromium_dom(dir / "report.html", "chromium_profile");
  ASSERT_FALSE(dom.empty()) << "chromium produced no DOM";
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("data-figures-rendered=\"(\\d+)\""))) << dom.substr(0, 500);
  EXPECT_EQ(std::stoi(m[1].str()), report.figure_count());
  EXPECT_NE(dom.find("&lt;unescaped?&gt;"), std::string::npos);
}

}  // namespace
}  // namespace biax
