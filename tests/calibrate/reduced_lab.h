#pragma once
// The reduced DEM "laboratory" of the calibration tests (dem_calibration_test, crash_test): ~220
// disks sheared to eps_s = 8 % at a hidden G, turned into an experiment folder with the DEM's
// true rotations.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/biaxial/protocol.h"
#include "biax/calibrate/experiment.h"
#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::calibrate::reduced_lab {

// The model keys shared by the laboratory and the calibration (the same packing seed).
inline const std::vector<std::string> kReducedModel{
    "sample.box_width=0.1", "sample.box_height=0.1", "sample.seed=7", "sample.generation_shear_modulus=26e9",
    "loading.final_shear_strain=0.08", "output.cs_window_start=0.05", "output.cs_window_end=0.08",
    "output.snapshot_strains=[]", "output.vtk=false", "output.figures=false"};

// The shear modulus the calibration tests hide in the laboratory, Pa.
inline constexpr double kHiddenShearModulus = 18e9;

// Runs the laboratory at shear modulus g_pa into root/lab and writes root/experiment.
inline void make_reduced_experiment(const std::filesystem::path& root, double g_pa) {
  biaxial::BiaxialConfig lab;
  ConfigSchema lab_schema;
  biaxial::bind_biaxial_config(lab_schema, lab);
  for (const auto& s : kReducedModel) lab_schema.apply_override(s);
  lab_schema.apply_override("material.shear_modulus=" + format_number(g_pa));
  lab_schema.apply_override("output.frame_interval=0.005");
  biaxial::RunOptions run;
  run.out_dir = root / "lab";
  run.progress = false;
  run.config_toml = lab_schema.to_toml();
  run.config_json = lab_schema.to_json();
  (void)biaxial::run_biaxial(lab, run);
  write_experiment_from_simulation(run.out_dir, root / "experiment", "quick_disks");
}

}  // namespace biax::calibrate::reduced_lab
