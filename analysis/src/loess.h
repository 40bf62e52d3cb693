#pragma once
// The boundary smoothing of the roundness measurement (roundness.h, step 2), apart so that its
// tests can check it against MATLAB's smooth on curves of known shape. Not installed.
#include <vector>

#include "biax/analysis/roundness.h"

namespace biax::analysis {

// MATLAB's smooth(x, y, span, 'loess' or 'lowess') for x sorted ascending (step 2 of roundness.h):
// `neighbours` points nearest in x (ties included), tricube weights (or none: uniform), local fit
// of the degree, evaluated at each x.
std::vector<double> loess_smooth(const std::vector<double>& x, const std::vector<double>& y, int neighbours, Loess degree,
                                 LoessWeights weights = LoessWeights::tricube);

}  // namespace biax::analysis
