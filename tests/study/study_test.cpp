// `biax study` on a tiny grid (3 shapes x 2 pressures of ~100 rods to eps_s = 10 %, a few seconds
// a run): bad study files stop before anything starts; a finished study reruns nothing; a killed
// study resumes to the same numbers; a failed run is reported and the others are collected; the
// report lays out every figure and map in Chromium.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/study/collect.h"
#include "biax/study/executor.h"
#include "biax/study/run_table.h"
#include "biax/study/study.h"
#include "biax/study/study_config.h"
#include "../chromium.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::study {
namespace {

namespace fs = std::filesystem;
using biax::testing::expect_one_line_error;
using biax::testing::run_biax;

fs::path scratch(const std::string& name) {
  const fs::path dir = biax::testing::temp_path("study_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Small enough for CI: ~100 rods in a 0.07 m box, to eps_s = 10 %, the band between 6 and 10 %.
const char* kTinyStudy = R"([study]
name = "tiny"
shapes = ["polygon_05", "polygon_20", "disk"]
sigma3 = [19.6e3, 39.2e3]
boundaries = ["walls"]
seeds = [3]
box_size = 0.07
band_sigma3 = 39.2e3
band_from = 0.06
band_to = 0.10

[simulate]
loading.final_shear_strain = 0.10
output.frame_interval = 0.01
output.snapshot_strains = [0.0, 0.10]
output.cs_window_start = 0.06
output.cs_window_end = 0.10
)";

fs::path write_study(const fs::path& dir, const std::string& text, const std::string& name = "study.toml") {
  std::ofstream(dir / name) << text;
  return dir / name;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(StudyConfig, BadStudyFilesAreOneLineAndStartNothing) {
  const fs::path dir = scratch("bad");
  struct Case {
    std::string text, needle;
  };
  const std::vector<Case> cases = {
      {replace(kTinyStudy, "\"polygon_20\"", "\"pentagram\""), "study.shapes: expected a shape"},
      {replace(kTinyStudy, "sigma3 = [19.6e3, 39.2e3]", "sigma3 = []"), "study.sigma3: expected at least one pressure"},
      {replace(kTinyStudy, "sigma3 = [19.6e3, 39.2e3]", "sigma3 = [39.2e3, 39.2e3]"), "duplicated cell"},
      {replace(kTinyStudy, "\"disk\"]", "\"disk\", \"polygon_5\"]"), "duplicated cell"},
      {replace(kTinyStudy, "loading.final_shear_strain", "loading.final_shear_strian"), "final_shear_strian"},
      {replace(kTinyStudy, "loading.final_shear_strain = 0.10", "loading.sigma3 = 1e3"), "the study's grid sets it"},
      {replace(kTinyStudy, "band_sigma3 = 39.2e3", "band_sigma3 = 58.8e3"), "study.band_sigma3"},
      {replace(kTinyStudy, "boundaries = [\"walls\"]", "boundaries = [\"rubber\"]"), "study.boundaries"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fs::path file = write_study(dir, cases[k].text, "bad_" + std::to_string(k) + ".toml");
    const fs::path out = dir / ("out_" + std::to_string(k));
    const auto r = run_biax("study " + file.string() + " --out " + out.string(), dir);
    expect_one_line_error(r, cases[k].needle);
    EXPECT_FALSE(fs::exists(out)) << "case " << k << " started something";
  }
  fs::remove_all(dir);
}

TEST(StudyConfig, GComesFromACalibrationFolderAndIsRecorded) {
  const fs::path dir = scratch("calibration");
  fs::create_directories(dir / "cal");
  // As biax calibrate writes it: the keys as a list (a study refused it as "type must be string").
  std::ofstream(dir / "cal" / "calibration.json")
      << R"({"G": 18.3e9, "G_sigma": 1.2e9, "parameter_keys": ["material.shear_modulus", "material.friction_particle"]})";
  const fs::path file = write_study(dir, kTinyStudy);
  const StudyConfig c = load_study_config(file, {}, dir / "cal");
  EXPECT_EQ(c.shear_modulus.kind, "calibration");
  EXPECT_DOUBLE_EQ(c.shear_modulus.value, 18.3e9);
  EXPECT_DOUBLE_EQ(c.shear_modulus.sigma, 1.2e9);
  // Every run gets it: the cells' configurations carry the calibrated G.
  const auto cells = build_run_table(c);
  EXPECT_NE(cell_config_toml(cells[0], 1, "t").find("shear_modulus = 1.83e+10"), std::string::npos) << cell_config_toml(cells[0], 1, "t");
  // --set names its source; both at once is refused.
  EXPECT_EQ(load_study_config(file, {"material.shear_modulus=20e9"}).shear_modulus.kind, "--set");
  EXPECT_DOUBLE_EQ(load_study_config(file, {"material.shear_modulus=20e9"}).shear_modulus.value, 20e9);
  EXPECT_THROW(load_study_config(file, {"material.shear_modulus=20e9"}, dir / "cal"), Error);
  EXPECT_EQ(load_study_config(file).shear_modulus.kind, "default");
  // One key as a string is read too; another first key, or none with G, is refused.
  std::ofstream(dir / "cal" / "calibration.json") << R"({"G": 18.3e9, "parameter_keys": "material.shear_modulus"})";
  EXPECT_DOUBLE_EQ(load_study_config(file, {}, dir / "cal").shear_modulus.value, 18.3e9);
  std::ofstream(dir / "cal" / "calibration.json") << R"({"G": 18.3e9, "parameter_keys": ["material.friction_particle"]})";
  EXPECT_THROW(load_study_config(file, {}, dir / "cal"), Error);
  std::ofstream(dir / "cal" / "calibration.json") << R"({"G_sigma": 1.2e9})";
  EXPECT_THROW(load_study_config(file, {}, dir / "cal"), Error);
  fs::remove_all(dir);
}

// Issue 28, item 17: one pressure gives M_cs no standard error. The tables hold an empty cell
// there (pandas and MATLAB read it as missing), never "nan", and the terminal says why.
TEST(OnePressureStudy, HasNoStandardErrorAndSaysSo) {
  const fs::path dir = scratch("one_pressure");
  const std::string one = replace(replace(kTinyStudy, "sigma3 = [19.6e3, 39.2e3]", "sigma3 = [39.2e3]"),
                                  "shapes = [\"polygon_05\", \"polygon_20\", \"disk\"]", "shapes = [\"disk\"]");
  const fs::path S = dir / "S";
  const std::string command = std::string(BIAX_BINARY) + " -q study " + write_study(dir, one).string() + " -j 1 --out " +
                              S.string() + " > " + (dir / "out.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << read_file(dir / "out.txt");
  EXPECT_NE(read_file(dir / "out.txt").find("(one run: no standard error)"), std::string::npos) << read_file(dir / "out.txt");
  for (const char* table : {"shapes.csv", "study.csv"}) EXPECT_EQ(read_file(S / table).find("nan"), std::string::npos) << table;
  const CsvTable shapes = read_csv(S / "shapes.csv");
  EXPECT_EQ(shapes.rows[0][shapes.column("m_cs_standard_error")], "");
  fs::remove_all(dir);
}

TEST(RunTable, HashFollowsTheConfigurationNotTheThreads) {
  const fs::path dir = scratch("hash");
  const StudyConfig config = load_study_config(write_study(dir, kTinyStudy));
  const auto cells = build_run_table(config);
  ASSERT_EQ(cells.size(), 6u);  // 3 shapes x 2 pressures x 1 boundary x 1 seed
  EXPECT_EQ(cells[0].id, "polygon_05_19.6kPa_walls_s3");
  EXPECT_EQ(cells.back().id, "disk_39.2kPa_walls_s3");
  for (std::size_t i = 0; i < cells.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_NE(cells[i].hash, cells[j].hash);
  // The same study again: the same hashes (what reuse rests on).
  const auto again = build_run_table(load_study_config(write_study(dir, kTinyStudy)));
  for (std::size_t i = 0; i < cells.size(); ++i) EXPECT_EQ(cells[i].hash, again[i].hash);
  // Any simulate key changes it; the thread count is not part of it.
  const auto other = build_run_table(load_study_config(dir / "study.toml", {"material.friction=0.3"}));
  EXPECT_NE(other[0].hash, cells[0].hash);
  EXPECT_NE(cell_config_toml(cells[0], 1, "t"), cell_config_toml(cells[0], 2, "t"));
  EXPECT_EQ(stable_hash("biax"), stable_hash("biax"));
  EXPECT_EQ(stable_hash(""), "cbf29ce484222325");  // FNV-1a 64 offset basis
  fs::remove_all(dir);
}

// [study.replicates]: more seeds for some cells, after the grid's cells of each boundary, kept in
// study.json's configuration; a replicate outside the grid, or one that repeats a grid seed, is
// refused before anything starts.
TEST(RunTable, ReplicatesAddSeedsToSomeCells) {
  const fs::path dir = scratch("replicates");
  const std::string with = replace(kTinyStudy, "[simulate]",
                                   "[study.replicates]\nshapes = [\"disk\", \"polygon_05\"]\nsigma3 = [39.2e3]\nseeds = [4, 5]\n\n[simulate]");
  const StudyConfig config = load_study_config(write_study(dir, with), {}, {}, {"walls", "periodic"});
  const auto cells = build_run_table(config);
  ASSERT_EQ(cells.size(), 2u * (6 + 4));  // per boundary: the 6 grid cells, then 2 shapes x 2 seeds
  EXPECT_EQ(cells[6].id, "disk_39.2kPa_walls_s4");
  EXPECT_EQ(cells[9].id, "polygon_05_39.2kPa_walls_s5");
  EXPECT_EQ(cells[10].id, "polygon_05_19.6kPa_periodic_s3");
  EXPECT_EQ(cells.back().id, "polygon_05_39.2kPa_periodic_s5");
  EXPECT_NE(cell_config_toml(cells[6], 1, "t").find("seed = 4"), std::string::npos);
  // The study in force round-trips through its TOML.
  const fs::path again = write_study(dir, config.to_toml(), "again.toml");
  EXPECT_EQ(build_run_table(load_study_config(again)).size(), cells.size());
  for (const auto& [text, needle] : std::vector<std::pair<std::string, std::string>>{
           {replace(with, "shapes = [\"disk\", \"polygon_05\"]", "shapes = [\"polygon_07\"]"), "study.replicates.shapes"},
           {replace(with, "seeds = [4, 5]", "seeds = [3, 4]"), "a duplicated cell"},
           {replace(with, "sigma3 = [39.2e3]\nseeds", "sigma3 = [58.8e3]\nseeds"), "study.replicates.sigma3"}}) {
    try {
      (void)load_study_config(write_study(dir, text, "bad.toml"));
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

double column_at(const CsvTable& t, const std::string& id, const std::string& column) {
  const std::size_t c_id = t.column("id"), c = t.column(column);
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t.rows[i][c_id] == id) return t.number(i, c);
  ADD_FAILURE() << id << " not in " << t.source;
  return NAN;
}

// The clean study, run once for every test process (ctest runs each test in its own): in a folder
// shared by the processes and named after the biax binary's time stamp, so a rebuilt biax runs
// it afresh and the others reuse it (the study's own reuse; concurrent processes wait on its lock).
class TinyStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(scratch("tiny"));
    const auto stamp = fs::last_write_time(BIAX_BINARY).time_since_epoch().count();
    shared_ = new fs::path(biax::testing::shared_temp_path("study_test_shared_" + stable_hash(std::to_string(stamp))));
    fs::create_directories(*shared_);
    const fs::path file = write_study(*dir_, kTinyStudy);
    write_study(*shared_, kTinyStudy);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
    for (;;) {
      first_ = new testing::RunResult(run_biax("study " + (*shared_ / "study.toml").string() + " -j 1 --out " + (*shared_ / "S").string(), *dir_));
      // Another test process is running it: wait (the folder's lock, or the study's own).
      if (first_->stderr_text.find("another biax") == std::string::npos || std::chrono::steady_clock::now() > deadline) break;
      delete first_;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    // The clean study's run time (-j 1: the runs one after the other), for the kill test's timing.
    if (first_->exit_code == 0) {
      const CsvTable t = read_csv(*shared_ / "S" / "study.csv");
      for (std::size_t i = 0; i < t.size(); ++i) clean_seconds_ += t.number(i, t.column("run_seconds"));
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete shared_;
    delete first_;
  }
  static fs::path* dir_;     // this process's outputs
  static fs::path* shared_;  // the clean study (S) and its study file
  static testing::RunResult* first_;
  static double clean_seconds_;
};
fs::path* TinyStudy::dir_ = nullptr;
fs::path* TinyStudy::shared_ = nullptr;
testing::RunResult* TinyStudy::first_ = nullptr;
double TinyStudy::clean_seconds_ = 0;

TEST_F(TinyStudy, EveryCellRunsAndIsCollected) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *shared_ / "S";
  for (const char* f : {"study.toml", "study.json", "runs.csv", "study.csv", "shapes.csv", "summary.json", "report.html"})
    EXPECT_TRUE(fs::exists(S / f)) << f;
  const CsvTable runs = read_csv(S / "study.csv");
  ASSERT_EQ(runs.size(), 6u);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs.rows[i][runs.column("status")], "complete");
    // docs/physics.md's quantities are there and physical: q > 0 at CS, p near sigma3 + q/2.
    const double p = runs.number(i, runs.column("p_cs")), q = runs.number(i, runs.column("q_cs")),
                 s3 = runs.number(i, runs.column("sigma3"));
    EXPECT_GT(q, 0);
    EXPECT_NEAR(p, s3 + q / 2, 0.02 * p);  // sigma_3 held to ~1 % (the servo's tolerance), p = sigma3 + q/2
    EXPECT_GT(runs.number(i, runs.column("z_m_cs")), 2.0);
    EXPECT_GT(runs.number(i, runs.column("r_m_7.5")), 0);
  }
  const CsvTable shapes = read_csv(S / "shapes.csv");
  ASSERT_EQ(shapes.size(), 3u);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const double m = shapes.number(i, shapes.column("m_cs"));
    EXPECT_GT(m, 0.1);
    EXPECT_LT(m, 3.0);
    EXPECT_EQ(shapes.integer(i, shapes.column("m_cs_points")), 2);
    EXPECT_GT(shapes.number(i, shapes.column("band_fraction")), 0.0);
    EXPECT_GT(shapes.number(i, shapes.column("z_m_cs_in_band")), 1.0);  // the contacts column reached the band
  }
  // R measured, in the order of the shapes' roundness: the pentagon is the least round.
  EXPECT_LT(shapes.number(0, shapes.column("roundness")), shapes.number(1, shapes.column("roundness")));
  EXPECT_LT(shapes.number(1, shapes.column("roundness")), shapes.number(2, shapes.column("roundness")) + 1e-9);
  // M_cs from the two pressures' CS points: the slope through the origin of their q against p.
  const double p1 = column_at(runs, "disk_19.6kPa_walls_s3", "p_cs"), q1 = column_at(runs, "disk_19.6kPa_walls_s3", "q_cs"),
               p2 = column_at(runs, "disk_39.2kPa_walls_s3", "p_cs"), q2 = column_at(runs, "disk_39.2kPa_walls_s3", "q_cs");
  EXPECT_NEAR(shapes.number(2, shapes.column("m_cs")), (p1 * q1 + p2 * q2) / (p1 * p1 + p2 * p2), 1e-9);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(S / "summary.json"));
  EXPECT_TRUE(j["complete"].get<bool>());
  EXPECT_EQ(j["study"]["shear_modulus"]["source"], "default");
  ASSERT_EQ(j["across_shapes"].size(), 1u);
  EXPECT_TRUE(j["across_shapes"][0]["fitted"].get<bool>());
  EXPECT_TRUE(j["across_shapes"][0].contains("m_cs_vs_roundness"));
}

TEST_F(TinyStudy, TheSameCommandAgainRerunsNothing) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *dir_ / "S_again";
  fs::copy(*shared_ / "S", S, fs::copy_options::recursive);
  const CsvTable before = read_csv(S / "study.csv");
  const auto mtime = fs::last_write_time(S / "runs" / "disk_39.2kPa_walls_s3" / "history.csv");
  const auto r = run_biax("study " + (*dir_ / "study.toml").string() + " -j 1 --out " + S.string(), *dir_);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CsvTable runs = read_csv(S / "runs.csv");
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs.rows[i][runs.column("status")], "reused");
  EXPECT_EQ(fs::last_write_time(S / "runs" / "disk_39.2kPa_walls_s3" / "history.csv"), mtime);
  const CsvTable after = read_csv(S / "study.csv");
  EXPECT_EQ(after.rows, before.rows);
}

// Issue 28, item 8: a reused run is checked first. A summary.json cut short and a history.csv that
// stops before the end of shear are not "done": the cells run again (their folders kept aside as
// <id>.unusable), the others are reused, and the study ends complete.
TEST_F(TinyStudy, AReusedRunWithCorruptOutputsRunsAgain) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *dir_ / "S_corrupt";
  fs::copy(*shared_ / "S", S, fs::copy_options::recursive);
  const fs::path a = S / "runs" / "disk_19.6kPa_walls_s3", b = S / "runs" / "polygon_05_39.2kPa_walls_s3";
  const std::string summary = read_file(a / "summary.json");
  write_file_atomic(a / "summary.json", summary.substr(0, summary.size() / 2));
  const std::string history = read_file(b / "history.csv");
  write_file_atomic(b / "history.csv", history.substr(0, history.size() / 3));
  const auto r = run_biax("study " + (*dir_ / "study.toml").string() + " -j 1 --out " + S.string(), *dir_);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CsvTable runs = read_csv(S / "runs.csv");
  int reused = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string id = runs.rows[i][runs.column("id")], status = runs.rows[i][runs.column("status")];
    if (id == a.filename() || id == b.filename()) EXPECT_EQ(status, "done") << id;
    else reused += status == "reused";
  }
  EXPECT_EQ(reused, 4);
  EXPECT_TRUE(fs::exists(S / "runs" / "disk_19.6kPa_walls_s3.unusable"));
  EXPECT_TRUE(nlohmann::json::parse(read_file(S / "summary.json"))["complete"].get<bool>());
  // The status of a study with a cell not run says so, and exits 2.
  fs::remove_all(a);
  const auto status = run_biax("study status " + S.string(), *dir_);
  EXPECT_EQ(status.exit_code, 2) << status.stderr_text;
}

// A finished run whose summary.json was deleted (its checkpoint, complete, still there) cannot be
// resumed: simulate --resume refuses a complete run. It runs again, its folder kept aside, and
// the study ends complete (it failed with exit 2 before).
TEST_F(TinyStudy, AFinishedRunWithoutItsSummaryRunsAgain) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *dir_ / "S_no_summary";
  fs::copy(*shared_ / "S", S, fs::copy_options::recursive);
  const fs::path a = S / "runs" / "disk_19.6kPa_walls_s3";
  ASSERT_TRUE(fs::exists(a / "checkpoint" / "protocol.json"));
  fs::remove(a / "summary.json");
  const auto r = run_biax("study " + (*dir_ / "study.toml").string() + " -j 1 --out " + S.string(), *dir_);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CsvTable runs = read_csv(S / "runs.csv");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs.rows[i][runs.column("id")] == a.filename()) {
      EXPECT_EQ(runs.rows[i][runs.column("status")], "done");
    }
  }
  EXPECT_TRUE(fs::exists(a / "summary.json"));
  EXPECT_TRUE(fs::exists(S / "runs" / "disk_19.6kPa_walls_s3.unusable"));
  EXPECT_TRUE(nlohmann::json::parse(read_file(S / "summary.json"))["complete"].get<bool>());
}

TEST_F(TinyStudy, AChangedConfigurationRerunsAndKeepsTheOldRun) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  // A copy of the finished study with one pressure more and one key changed for every run.
  const fs::path S = *dir_ / "S_changed";
  fs::copy(*shared_ / "S", S, fs::copy_options::recursive);
  const fs::path file = write_study(*dir_, replace(kTinyStudy, "shapes = [\"polygon_05\", \"polygon_20\", \"disk\"]", "shapes = [\"disk\"]"),
                                    "one_shape.toml");
  // Same cells (disk at both pressures): reused.
  auto r = run_biax("study " + file.string() + " -j 1 --no-collect --out " + S.string(), *dir_);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  CsvTable runs = read_csv(S / "runs.csv");
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs.rows[0][runs.column("status")], "reused");
  // Another configuration (the final strain): both rerun, the old folders kept aside.
  r = run_biax("study " + file.string() + " -j 1 --no-collect --set loading.final_shear_strain=0.09 --set output.cs_window_end=0.09 --out " +
                   S.string(),
               *dir_);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  runs = read_csv(S / "runs.csv");
  EXPECT_EQ(runs.rows[0][runs.column("status")], "done");
  bool kept = false;
  for (const auto& e : fs::directory_iterator(S / "runs"))
    kept = kept || e.path().filename().string().rfind("disk_19.6kPa_walls_s3.superseded-", 0) == 0;
  EXPECT_TRUE(kept);
}

TEST_F(TinyStudy, AKilledStudyResumesToTheSameNumbers) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *dir_ / "S_killed";
  // Checkpoints every ~0.1 s so that a kill always finds some; it is part of the configuration,
  // so this study's runs are compared with the clean one's numbers, not its hashes.
  const std::string args = std::string(BIAX_BINARY) + " -q study " + (*dir_ / "study.toml").string() +
                           " -j 1 --set output.checkpoint_minutes=0.002 --out " + S.string();
  for (int kill_round = 0; kill_round < 2; ++kill_round) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl("/bin/sh", "sh", "-c", (args + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // Kill the study (SIGKILL: no chance to clean up) as soon as a run is part-way, with a
    // checkpoint and no summary; then once more a little later, wherever it is.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(2 * clean_seconds_ + 10);
    auto part_way = [&] {
      std::error_code ec;
      if (!fs::exists(S / "runs", ec)) return false;
      for (const auto& e : fs::directory_iterator(S / "runs", ec))
        if (fs::exists(e.path() / "checkpoint" / "protocol.json") && !fs::exists(e.path() / "summary.json")) return true;
      return false;
    };
    while (!part_way() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (kill_round == 1) std::this_thread::sleep_for(std::chrono::duration<double>(0.15 * clean_seconds_));
    std::system(("pkill -KILL -f -- '--out " + S.string() + "$'").c_str());
    int status = 0;
    waitpid(pid, &status, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the runs die with the study
  }
  const CsvTable interrupted = read_csv(S / "runs.csv");
  int unfinished = 0;
  for (std::size_t i = 0; i < interrupted.size(); ++i) unfinished += interrupted.rows[i][interrupted.column("status")] != "reused" &&
                                                                     interrupted.rows[i][interrupted.column("status")] != "done";
  EXPECT_GT(unfinished, 0) << "the kill came too late to interrupt anything";
  const auto r = run_biax(args.substr(args.find(" study ") + 1) + "", *dir_);  // the same command again
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const CsvTable runs = read_csv(S / "runs.csv");
  int resumed = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string status = runs.rows[i][runs.column("status")];
    EXPECT_TRUE(status == "reused" || status == "done") << runs.rows[i][0] << " " << status;
  }
  for (const auto& e : fs::directory_iterator(S / "runs"))
    if (fs::exists(e.path() / "log.txt")) {
      std::ifstream log(e.path() / "log.txt");
      const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
      resumed += text.find("resuming") != std::string::npos;
    }
  EXPECT_GT(resumed, 0) << "no run was resumed from a checkpoint";
  // Resume is bit-identical (same thread count): the numbers are the clean study's.
  const CsvTable clean = read_csv(*shared_ / "S" / "study.csv"), killed = read_csv(S / "study.csv");
  ASSERT_EQ(killed.size(), clean.size());
  for (const char* c : {"q_over_p_cs", "eps_v_end", "r_m_7.5", "z_m_cs"})
    for (std::size_t i = 0; i < clean.size(); ++i)
      EXPECT_EQ(killed.number(i, killed.column(c)), clean.number(i, clean.column(c))) << clean.rows[i][0] << " " << c;
}

// An executor that breaks one job (its input file does not exist) and runs the rest for real.
class BreakOneJob final : public Executor {
 public:
  BreakOneJob(std::string id) : id_(std::move(id)), local_(make_local_executor({1, BIAX_BINARY, 1.0})) {}
  std::string name() const override { return "test"; }
  std::vector<JobOutcome> run(const std::vector<RunJob>& jobs, const std::function<void(const JobOutcome&)>& on_end,
                              const std::function<void(const ExecutorStatus&)>& on_status) override {
    std::vector<RunJob> copy = jobs;
    for (auto& j : copy)
      if (j.id == id_) {
        const fs::path dir = j.dir;
        j.prepare = [dir](int) { return std::vector<std::string>{"simulate", (dir / "no_such_input.toml").string(), "--out", dir.string()}; };
      }
    return local_->run(copy, on_end, on_status);
  }

 private:
  std::string id_;
  std::unique_ptr<Executor> local_;
};

TEST_F(TinyStudy, AFailedRunIsReportedAndTheOthersCollected) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  const fs::path S = *dir_ / "S_failed";
  fs::copy(*shared_ / "S", S, fs::copy_options::recursive);
  fs::remove_all(S / "runs" / "polygon_20_19.6kPa_walls_s3");
  BreakOneJob executor("polygon_20_19.6kPa_walls_s3");
  StudyOptions options;
  options.out_dir = S;
  options.executor = &executor;
  options.progress = false;
  const StudySummary summary = run_study(load_study_config(*dir_ / "study.toml"), options);
  EXPECT_EQ(summary.failed, 1);
  EXPECT_EQ(summary.reused, 5);
  EXPECT_NE(summary.brief_report().find("no_such_input.toml"), std::string::npos) << summary.brief_report();
  const StudyResults results = collect_study(S);
  ASSERT_EQ(results.missing.size(), 1u);
  EXPECT_NE(results.missing[0].find("polygon_20_19.6kPa"), std::string::npos);
  for (const auto& s : results.shapes)
    if (s.shape == "polygon_20") {
      EXPECT_EQ(s.runs_complete, 1);
      EXPECT_EQ(s.m_cs.points, 1);  // fitted on what is complete
    }
  std::ifstream html(S / "report.html");
  const std::string text((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("INCOMPLETE"), std::string::npos);
}

TEST_F(TinyStudy, TheReportRendersEveryFigureAndMapInChromium) {
  ASSERT_EQ(first_->exit_code, 0) << first_->stderr_text;
  if (std::system("command -v chromium >/dev/null 2>&1") != 0) GTEST_SKIP() << "chromium not installed (setup.sh installs it)";
  const std::string dom = testing::chromium_dom(*shared_ / "S" / "report.html", "chromium_profile_study");
  ASSERT_FALSE(dom.empty());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("data-figures-rendered=\"(\\d+)\"")));
  // 9 figures per boundary: q/p, eps_v, q-p at CS, M-R, r_m-R, Z-R, rotation ratio, band r_m, band Z.
  EXPECT_EQ(std::stoi(m[1]), 9);
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("data-images-rendered=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), 6);  // a rotation map and a band map per shape
  EXPECT_NE(dom.find("G = 26 GPa (default)"), std::string::npos);
}

}  // namespace
}  // namespace biax::study
