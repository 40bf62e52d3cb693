#pragma once
// A particle map of local deviatoric strain (OpenCV drawing): particles at or below the band
// threshold light grey, band particles from light orange (threshold) to dark red (the colour
// bar's top), darker grey without a strain, with a colour bar. Drawn in the first state's
// positions.
#include <opencv2/core.hpp>

#include "biax/analysis/local_strain.h"
#include "biax/analysis/state_pairs.h"

namespace biax::analysis {

struct StrainMapOptions {
  int max_width_px = 1024;  // the sample's longer side is drawn this long
  double eps_s_limit = 0;   // top of the colour bar (0: max(2 x threshold, 98th percentile))
};

cv::Mat draw_strain_map(const MatchedStates& states, const LocalStrainResult& strains,
                        const LocalStrainOptions& options, const StrainMapOptions& map = {});

}  // namespace biax::analysis
