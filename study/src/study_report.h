#pragma once
// The study's figures (gnuplot data + script + SVG/PNG in S/figures/) and S/report.html.
#include <filesystem>

#include "biax/study/collect.h"
#include "biax/study/study_config.h"

namespace biax::study {

// Adds the files written to results.outputs.
void write_study_report(const std::filesystem::path& study_dir, const StudyConfig& config, StudyResults& results);

}  // namespace biax::study
