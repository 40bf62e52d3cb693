// Issue 16, the simulate side: a run that would end silently wrong is refused with one line —
// confining pressures the rods cannot carry or the time step cannot resolve, an isotropic phase
// that did not converge, snapshots past the end of shear, an edited or truncated protocol.json,
// and --resume with an --out elsewhere.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"
#include "quick_config.h"
#include "../temp_dir.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;

// The error load_biaxial_config gives for the quick example with `overrides` ("" when none).
std::string quick_error(const std::vector<std::string>& overrides) {
  try {
    (void)load_biaxial_config(std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml", overrides);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Sigma3Bounds, FollowFromTheContactLawAndTheTimeStep) {
  const BiaxialConfig quick = load_biaxial_config(std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml", {});
  const Sigma3Bounds b = sigma3_bounds(quick);
  // config.cpp's figures for the quick example: 1.2e-9 Pa to 8.6e6 Pa.
  EXPECT_NEAR(b.highest, 8.6e6, 0.1e6);
  EXPECT_NEAR(b.lowest, 1.2e-9, 0.1e-9);
  // The upper bound is Hertz: f ~ K sqrt(R*) delta^1.5 at a fixed delta/r, so it scales with G / (1 - nu)
  // and with 1 / thickness.
  BiaxialConfig softer = quick;
  softer.shear_modulus /= 10;
  EXPECT_NEAR(sigma3_bounds(softer).highest, b.highest / 10, 1e-6 * b.highest);
  BiaxialConfig thin = quick;
  thin.thickness = 0.05;
  EXPECT_NEAR(sigma3_bounds(thin).highest, b.highest * 20, 1e-6 * b.highest * 20);
  // Every pressure the shipped examples and the demo use is well inside.
  EXPECT_LT(b.lowest, 1.0);
  EXPECT_GT(b.highest, 200e3);
}

TEST(Sigma3Bounds, OutOfBoundsAndNonFiniteAreRefusedByValidation) {
  // inf is not a number a configuration takes (the schema says so before any range).
  EXPECT_NE(quick_error({"loading.sigma3=inf"}).find("key 'loading.sigma3': expected a finite number, got inf"),
            std::string::npos);
  for (const char* value : {"1e300", "1e-300", "1e8"}) {
    const std::string m = quick_error({std::string("loading.sigma3=") + value});
    EXPECT_NE(m.find("key 'loading.sigma3'"), std::string::npos) << value << ": " << m;
    EXPECT_NE(m.find("1.17e-09 to 8.63e+06 Pa"), std::string::npos) << value << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_EQ(quick_error({"loading.sigma3=19.6e3"}), "");
  EXPECT_EQ(quick_error({"loading.sigma3=1"}), "");
}

TEST(SnapshotStrains, NoneWithinTheShearIsRefusedSomePastAreWarned) {
  const std::string m = quick_error({"output.snapshot_strains=[0.07, 0.06]"});
  EXPECT_NE(m.find("key 'output.snapshot_strains'"), std::string::npos) << m;
  EXPECT_NE(m.find("loading.final_shear_strain = 0.05"), std::string::npos) << m;
  EXPECT_NE(m.find("got 0.06"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_EQ(quick_error({"output.snapshot_strains=[0.0, 0.05]"}), "");
  EXPECT_EQ(quick_error({"output.snapshot_strains=[]"}), "");
  // Some past the end: accepted, and named for the run's warnings.
  const BiaxialConfig some =
      load_biaxial_config(std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml", {"output.snapshot_strains=[0.0, 0.07]"});
  EXPECT_EQ(snapshots_past_end(some), std::vector<double>{0.07});
  // The default list is a shorter test's too: its marks past the end are left out, unwarned.
  BiaxialConfig shorter;
  shorter.final_shear_strain = 0.1;
  shorter.cs_window_start = 0.05;
  shorter.cs_window_end = 0.1;
  EXPECT_NO_THROW(shorter.validate());
  EXPECT_TRUE(snapshots_past_end(shorter).empty());
}

// 20 small rods: a box 2 cm wide, a few seconds for the isotropic phase's whole step budget.
const std::vector<std::string> kTiny{"sample.particle_count=20", "sample.big_diameter=0.006", "sample.small_diameter=0.004",
                                     "output.figures=false", "output.vtk=false"};

std::vector<std::string> tiny(std::vector<std::string> more) {
  std::vector<std::string> v = kTiny;
  v.insert(v.end(), more.begin(), more.end());
  return v;
}

TEST(IsotropicConvergence, AnUnconvergedPhaseIsAnErrorUnlessAllowed) {
  // An isotropic tolerance no packing meets: the phase uses its whole budget.
  auto q = testing::quick_setup("unconverged", tiny({"loading.isotropic_tolerance=1e-15"}));
  try {
    (void)run_biaxial(q.config, q.options);
    ADD_FAILURE() << "an unconverged isotropic phase went on to shear";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("isotropic compression"), std::string::npos) << m;
    EXPECT_NE(m.find("did not converge"), std::string::npos) << m;
    EXPECT_NE(m.find("loading.allow_unconverged_isotropic = true"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(q.options.out_dir / "history.csv"));
  fs::remove_all(q.options.out_dir);

  auto allowed = testing::quick_setup("unconverged_allowed",
                                      tiny({"loading.isotropic_tolerance=1e-15", "loading.allow_unconverged_isotropic=true"}));
  allowed.options.stop_at_eps_s = 0;
  const BiaxialSummary s = run_biaxial(allowed.config, allowed.options);
  EXPECT_TRUE(s.stopped_early);
  fs::remove_all(allowed.options.out_dir);
}

// A tiny run stopped early in shear, its checkpoint ready for a resume.
testing::QuickSetup stopped_run(const std::string& name) {
  auto q = testing::quick_setup(name, tiny({"loading.final_shear_strain=0.01", "output.snapshot_strains=[0.0]",
                                            "output.cs_window_start=0.005", "output.cs_window_end=0.01"}));
  q.options.stop_at_eps_s = 0.003;
  EXPECT_TRUE(run_biaxial(q.config, q.options).stopped_early);
  q.options.stop_at_eps_s = -1;
  q.options.resume = true;
  return q;
}

std::string resume_error(const testing::QuickSetup& q) {
  try {
    (void)run_biaxial(q.config, q.options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ProtocolCheckpoint, AOneDigitEditIsRefusedNamingTheFile) {
  auto q = stopped_run("protocol_edit");
  const fs::path protocol = q.options.out_dir / "checkpoint" / "protocol.json";
  std::string text = read_file(protocol);
  // One digit of the servo's integral term (a value the shear goes on from).
  std::size_t at = text.find("\"right_servo_integral\":");
  ASSERT_NE(at, std::string::npos);
  at = text.find_first_of("123456789", at + 23);
  ASSERT_NE(at, std::string::npos);
  text[at] = text[at] == '9' ? '8' : static_cast<char>(text[at] + 1);
  write_file_atomic(protocol, text);
  const std::string m = resume_error(q);
  EXPECT_NE(m.find(protocol.string()), std::string::npos) << m;
  EXPECT_NE(m.find("checksum mismatch"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(q.options.out_dir / "history.csv"));
  fs::remove_all(q.options.out_dir);
}

TEST(ProtocolCheckpoint, ATruncatedFileIsRefusedNamingTheFile) {
  auto q = stopped_run("protocol_truncated");
  const fs::path protocol = q.options.out_dir / "checkpoint" / "protocol.json";
  const std::string text = read_file(protocol);
  write_file_atomic(protocol, text.substr(0, text.size() / 2));
  const std::string m = resume_error(q);
  EXPECT_EQ(m.rfind(protocol.string() + ": ", 0), 0u) << m;
  EXPECT_NE(m.find("truncated or corrupt"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  // The untouched checkpoint still resumes (the checksum reads back what was written).
  write_file_atomic(protocol, text);
  EXPECT_EQ(resume_error(q), "");
  EXPECT_TRUE(fs::exists(q.options.out_dir / "history.csv"));
  fs::remove_all(q.options.out_dir);
}

// Issue 28, messages: each names a key that exists and a range that is one.
TEST(Messages, NameTheKeyTheUserSetAndAPossibleRange) {
  // inf reached the engine, which named its own field (material.friction_particle).
  EXPECT_NE(quick_error({"material.friction=inf"}).find("key 'material.friction': expected a finite number, got inf"),
            std::string::npos)
      << quick_error({"material.friction=inf"});
  // A step above the stable one advised dem.force_time_step, a key --set refuses.
  const std::string big = quick_error({"numerics.time_step=1e-3"});
  EXPECT_NE(big.find("key 'numerics.time_step': expected at most"), std::string::npos) << big;
  EXPECT_EQ(big.find("dem."), std::string::npos) << big;
  // A tiny step printed a sigma3 range whose bottom (9.07e34 Pa) was above its top.
  const std::string tiny = quick_error({"numerics.time_step=1e-12"});
  EXPECT_NE(tiny.find("key 'numerics.time_step': 1e-12 s is too small"), std::string::npos) << tiny;
  EXPECT_NE(tiny.find("expected at least"), std::string::npos) << tiny;
  // The step it names is enough: the quick example at that step validates.
  const std::string at = tiny.substr(tiny.find("at least ") + 9);
  EXPECT_EQ(quick_error({"numerics.time_step=" + at.substr(0, at.find(' '))}), "");
}

TEST(SimulateCli, ResumeWithAnotherOutIsRefused) {
  const fs::path dir = biax::testing::temp_path("resume_out");
  fs::create_directories(dir / "run");
  const fs::path err = dir / "stderr.txt";
  const std::string command = std::string(BIAX_BINARY) + " simulate --resume " + (dir / "run").string() + " --out " +
                              (dir / "elsewhere").string() + " 2> " + err.string();
  const int status = std::system(command.c_str());
  EXPECT_NE(status, 0);
  const std::string m = read_file(err);
  EXPECT_NE(m.find("--out"), std::string::npos) << m;
  EXPECT_NE(m.find("--resume"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), m.size() - 1) << m;  // one line
  EXPECT_FALSE(fs::exists(dir / "elsewhere"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::biaxial
