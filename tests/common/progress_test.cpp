// The progress bar's observer (the Python module's callback and any library caller's): it sees
// every update and, once, the end of the work, whether or not the bar is drawn.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "biax/common/progress.h"

namespace biax {
namespace {

TEST(ProgressBar, TheObserverAlwaysSeesTheEnd) {
  std::vector<double> seen;
  {
    ProgressBar bar("work", 2.5, false);  // not drawn, as off a terminal
    bar.set_observer([&](double done, const std::string&) { seen.push_back(done); });
    bar.update(0.5);
    bar.update(1.0);
    bar.finish("done");
    bar.finish("again");  // once only
  }
  EXPECT_EQ(seen, (std::vector<double>{0.5, 1.0, 2.5}));
}

TEST(ProgressBar, WorkStoppedBeforeItsEndIsNotReportedAsFinished) {
  std::vector<double> seen;
  {
    ProgressBar bar("work", 1.0, false);
    bar.set_observer([&](double done, const std::string&) { seen.push_back(done); });
    bar.update(0.25);
  }  // destroyed without finish(): an interrupted phase
  EXPECT_EQ(seen, (std::vector<double>{0.25}));
}

}  // namespace
}  // namespace biax
