// `biax study --backend slurm` against a real Slurm: a one-node cluster (munged, slurmctld and
// slurmd from Debian's slurm-wlm and munge, as root, state and sockets in a temporary folder,
// loopback only) started for the test process and stopped after it, also on failure. A tiny study
// (2 shapes x 2 pressures of ~100 rods to eps_s = 6 %) runs as a job array and a dependent collect
// job and gives the local back end's numbers bit for bit; a task cancelled mid-run is the only
// one submitted again, and resumes from its checkpoint. When the daemons cannot start, the tests
// fail with the daemon's own log line: they never pass by skipping.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "biax/common/csv.h"
#include "biax/study/executor.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::study {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// kTinyStudy's style (study_test.cpp), shorter: 2 shapes x 2 pressures, to eps_s = 6 %.
const char* kSlurmStudy = R"([study]
name = "tiny_slurm"
shapes = ["polygon_05", "disk"]
sigma3 = [19.6e3, 39.2e3]
boundaries = ["walls"]
seeds = [3]
box_size = 0.07
band_sigma3 = 39.2e3
band_from = 0.02
band_to = 0.06

[simulate]
loading.final_shear_strain = 0.06
output.frame_interval = 0.01
output.snapshot_strains = [0.0, 0.06]
output.cs_window_start = 0.02
output.cs_window_end = 0.06
)";

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A shell command's exit code and its stdout and stderr together.
struct Shell {
  int exit_code = -1;
  std::string out;
};
Shell shell(const std::string& command) {
  Shell r;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen((command + " 2>&1").c_str(), "r"), pclose);
  if (!pipe) return r;
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe.get())) r.out += buffer;
  const int status = pclose(pipe.release());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The line of a daemon's log that says why it stopped: the last error or fatal line, else the last.
std::string why_from_log(const fs::path& log) {
  std::istringstream in(read_text(log));
  std::string line, last, last_error;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    last = line;
    if (line.find("error") != std::string::npos || line.find("fatal") != std::string::npos || line.find("Error") != std::string::npos)
      last_error = line;
  }
  return log.filename().string() + ": " + (last_error.empty() ? (last.empty() ? "(empty)" : last) : last_error);
}

// Runs a daemon in the foreground as our child, its stdout and stderr into `log`.
pid_t start_daemon(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  setsid();
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
  }
  std::vector<std::string> text = argv;
  std::vector<char*> args;
  for (auto& a : text) args.push_back(a.data());
  args.push_back(nullptr);
  execvp(args[0], args.data());
  std::fprintf(stderr, "error: cannot start %s\n", args[0]);
  _exit(127);
}

bool exited(pid_t pid) {
  int status = 0;
  return pid > 0 && waitpid(pid, &status, WNOHANG) == pid;
}

// A TCP port free on loopback now (the kernel's pick).
int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof a;
  int port = 0;
  if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size) == 0)
    port = ntohs(a.sin_port);
  if (fd >= 0) close(fd);
  return port;
}

// The one-node cluster, on ports free when it starts. Clusters of concurrent test processes take
// turns (a lock file in /tmp held while the cluster lives): each has the machine's 2 CPUs.
class Cluster {
 public:
  fs::path root, conf;
  std::string error;  // why it did not start ("" when it did)

  bool start() {
    lock_fd_ = open(biax::testing::shared_temp_path("slurm_test.lock").c_str(), O_RDWR | O_CREAT, 0644);
    if (lock_fd_ < 0 || flock(lock_fd_, LOCK_EX) != 0) return fail("cannot take /tmp/biax_slurm_test.lock");
    root = biax::testing::temp_path("slurm_test");
    fs::remove_all(root);
    for (const char* d : {"munge", "state", "spool", "log"}) fs::create_directories(root / d);
    fs::permissions(root / "munge", fs::perms::owner_all, fs::perm_options::replace);
    for (const char* tool : {"mungekey", "munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel"})
      if (shell(std::string("command -v ") + tool).exit_code != 0)
        return fail(std::string(tool) + " not found: install slurm-wlm and munge (setup.sh does)");

    // munge: a fresh key, its socket, pid and log here; Slurm is pointed at the socket.
    const fs::path m = root / "munge";
    Shell r = shell("mungekey --create --force --keyfile=" + (m / "munge.key").string());
    if (r.exit_code != 0) return fail("mungekey: " + r.out);
    munged_ = start_daemon({"munged", "--foreground", "--force", "--key-file=" + (m / "munge.key").string(),
                            "--socket=" + (m / "munge.socket").string(), "--pid-file=" + (m / "munged.pid").string(),
                            "--log-file=" + (m / "munged.log").string(), "--seed-file=" + (m / "munged.seed").string()},
                           root / "log" / "munged.out");
    for (auto t = Clock::now(); !fs::exists(m / "munge.socket") && Clock::now() - t < std::chrono::seconds(10);)
      if (exited(munged_)) return fail("munged exited: " + why_from_log(m / "munged.log") + " | " + why_from_log(root / "log" / "munged.out"));
      else std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!fs::exists(m / "munge.socket")) return fail("munged made no socket: " + why_from_log(m / "munged.log"));

    // The node as slurmd sees it (its memory), declared with 2 CPUs.
    r = shell("slurmd -C");
    std::smatch match;
    const std::string memory = std::regex_search(r.out, match, std::regex("RealMemory=(\\d+)")) ? match[1].str() : "1000";
    conf = root / "slurm.conf";
    const int ctld_port = free_port();
    int slurmd_port = free_port();
    while (slurmd_port == ctld_port) slurmd_port = free_port();
    const std::string R = root.string();
    std::ofstream(conf) << "# biax's Slurm test: one node, this machine, loopback only\n"
                        << "ClusterName=biaxtest\nSlurmctldHost=localhost\nSlurmctldPort=" << ctld_port
                        << "\nSlurmdPort=" << slurmd_port << "\n"
                        << "SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nCredType=cred/munge\n"
                        << "AuthInfo=socket=" << (m / "munge.socket").string() << "\n"
                        << "StateSaveLocation=" << R << "/state\nSlurmdSpoolDir=" << R << "/spool\n"
                        << "SlurmctldPidFile=" << R << "/slurmctld.pid\nSlurmdPidFile=" << R << "/slurmd.pid\n"
                        << "SlurmctldLogFile=" << R << "/log/slurmctld.log\nSlurmdLogFile=" << R << "/log/slurmd.log\n"
                        << "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n"
                        << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nMpiDefault=none\n"
                        << "JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n"
                        // Each job's start and end, for the test's check that collect ran after the runs.
                        << "JobCompType=jobcomp/filetxt\nJobCompLoc=" << R << "/log/jobcomp.txt\n"
                        << "ReturnToService=2\nKillWait=2\nMinJobAge=600\nSchedulerParameters=sched_interval=1\n"
                        << "NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 RealMemory=" << memory << " State=UNKNOWN\n"
                        << "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n";
    // The client tools (and every biax and job started from here) read this configuration.
    setenv("SLURM_CONF", conf.c_str(), 1);

    slurmctld_ = start_daemon({"slurmctld", "-D", "-i", "-f", conf.string()}, root / "log" / "slurmctld.out");
    slurmd_ = start_daemon({"slurmd", "-D", "-N", "localhost", "-f", conf.string()}, root / "log" / "slurmd.out");
    const auto t0 = Clock::now();
    std::string state;
    while (Clock::now() - t0 < std::chrono::seconds(60)) {
      if (exited(slurmctld_)) return fail("slurmctld exited: " + why_from_log(root / "log" / "slurmctld.log") + " | " + why_from_log(root / "log" / "slurmctld.out"));
      if (exited(slurmd_)) return fail("slurmd exited: " + why_from_log(root / "log" / "slurmd.log") + " | " + why_from_log(root / "log" / "slurmd.out"));
      state = shell("sinfo -h -o %T").out;
      while (!state.empty() && (state.back() == '\n' || state.back() == ' ')) state.pop_back();
      if (state == "idle") return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return fail("the node is not idle after 60 s (sinfo: '" + state + "'): " + why_from_log(root / "log" / "slurmd.log") + " | " +
                why_from_log(root / "log" / "slurmctld.log"));
  }

  void stop() {
    if (!conf.empty() && slurmctld_ > 0 && !exited(slurmctld_)) {
      (void)shell("scancel --me");
      for (auto t = Clock::now(); Clock::now() - t < std::chrono::seconds(10);) {
        if (shell("squeue -h").out.empty()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
    for (pid_t* pid : {&slurmd_, &slurmctld_, &munged_}) {
      if (*pid <= 0) continue;
      kill(*pid, SIGTERM);
      int status = 0;
      const auto t = Clock::now();
      while (waitpid(*pid, &status, WNOHANG) == 0 && Clock::now() - t < std::chrono::seconds(5))
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (waitpid(*pid, &status, WNOHANG) == 0) {
        kill(*pid, SIGKILL);
        waitpid(*pid, &status, 0);
      }
      *pid = -1;
    }
    // What the daemons left (a job step, a run of a task): every process whose environment has
    // this cluster's SLURM_CONF, by pid.
    if (!conf.empty()) {
      const std::string mark = "SLURM_CONF=" + conf.string();
      for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string name = e.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos || std::stoi(name) == getpid()) continue;
        std::ifstream env(e.path() / "environ", std::ios::binary);
        std::string entry;
        while (std::getline(env, entry, '\0'))
          if (entry == mark) {
            kill(std::stoi(name), SIGKILL);
            break;
          }
      }
      unsetenv("SLURM_CONF");
    }
    if (!root.empty() && !std::getenv("BIAX_KEEP_SLURM_TEST")) fs::remove_all(root);
    if (lock_fd_ >= 0) close(lock_fd_);
    lock_fd_ = -1;
  }

 private:
  bool fail(const std::string& why) {
    error = why;
    return false;
  }
  int lock_fd_ = -1;
  pid_t munged_ = -1, slurmctld_ = -1, slurmd_ = -1;
};

// A job's record in jobcomp.txt (JobId=.. JobState=.. StartTime=.. EndTime=.. ArrayJobId=..).
using JobRecord = std::map<std::string, std::string>;
std::vector<JobRecord> job_records(const fs::path& jobcomp) {
  std::vector<JobRecord> records;
  std::istringstream in(read_text(jobcomp));
  std::string line;
  while (std::getline(in, line)) {
    JobRecord r;
    std::istringstream words(line);
    std::string word;
    while (words >> word) {
      const auto eq = word.find('=');
      if (eq != std::string::npos) r[word.substr(0, eq)] = word.substr(eq + 1);
    }
    records.push_back(std::move(r));
  }
  return records;
}

class SlurmStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cluster_ = new Cluster;
    up_ = cluster_->start();
    if (!up_) return;
    dir_ = new fs::path(cluster_->root / "work");
    fs::create_directories(*dir_);
    // Its own copy of biax: a rebuild of build/biax while the jobs run must not change what they run.
    biax_ = new fs::path(cluster_->root / "biax");
    fs::copy_file(BIAX_BINARY, *biax_);
    std::ofstream(*dir_ / "study.toml") << kSlurmStudy;
  }
  static void TearDownTestSuite() {
    cluster_->stop();
    delete cluster_;
    delete dir_;
    delete biax_;
  }

  // `biax -q ARGS`, stdout and stderr.
  static Shell biax(const std::string& args) { return shell(biax_->string() + " -q " + args); }
  static std::string study_command(const fs::path& out, const std::string& extra = "") {
    return "study " + (*dir_ / "study.toml").string() + " --backend slurm --cpus-per-task 1 " + extra + " --out " + out.string();
  }
  static nlohmann::json jobs_json(const fs::path& S) { return nlohmann::json::parse(read_text(S / "slurm" / "jobs.json")); }

  // Waits until Slurm has recorded the job's end (jobcomp.txt); returns its record.
  static JobRecord wait_for_job(const std::string& id, double timeout_seconds) {
    const auto t0 = Clock::now();
    while (std::chrono::duration<double>(Clock::now() - t0).count() < timeout_seconds) {
      for (const auto& r : job_records(cluster_->root / "log" / "jobcomp.txt"))
        if (r.count("JobId") && r.at("JobId") == id) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    ADD_FAILURE() << "job " << id << " has not ended after " << timeout_seconds << " s; squeue:\n" << shell("squeue").out;
    return {};
  }

  static std::map<std::string, std::string> statuses(const fs::path& S) {
    const CsvTable t = read_csv(S / "runs.csv");
    std::map<std::string, std::string> s;
    for (std::size_t i = 0; i < t.size(); ++i) s[t.rows[i][t.column("id")]] = t.rows[i][t.column("status")];
    return s;
  }

  static Cluster* cluster_;
  static bool up_;
  static fs::path* dir_;
  static fs::path* biax_;
};
Cluster* SlurmStudy::cluster_ = nullptr;
bool SlurmStudy::up_ = false;
fs::path* SlurmStudy::dir_ = nullptr;
fs::path* SlurmStudy::biax_ = nullptr;

TEST_F(SlurmStudy, TheGridRunsAsAJobArrayThenCollectsAndEqualsTheLocalRun) {
  ASSERT_TRUE(up_) << "the Slurm cluster did not start: " << cluster_->error;
  const fs::path S = *dir_ / "S", L = *dir_ / "L";
  // The same grid on the local back end, one thread per run, alongside.
  Shell local;
  std::thread local_run([&] { local = biax("study " + (*dir_ / "study.toml").string() + " --backend local -j 1 --out " + L.string()); });
  const Shell submitted = biax(study_command(S));
  local_run.join();
  ASSERT_EQ(submitted.exit_code, 0) << submitted.out;
  ASSERT_EQ(local.exit_code, 0) << local.out;
  EXPECT_NE(submitted.out.find("squeue -j"), std::string::npos) << submitted.out;
  for (const auto& [id, status] : statuses(S)) EXPECT_EQ(status, "submitted") << id;

  const nlohmann::json jobs = jobs_json(S);
  ASSERT_EQ(jobs["submissions"].size(), 1u);
  const std::string array = jobs["submissions"][0]["array_job"], collect = jobs["submissions"][0]["collect_job"];
  ASSERT_EQ(jobs["submissions"][0]["tasks"].size(), 4u);
  const std::string script = read_text(S / "slurm" / "study_array.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=0-3\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=1\n"), std::string::npos);
  EXPECT_NE(script.find("BIAX='" + biax_->string() + "'"), std::string::npos);

  const JobRecord c = wait_for_job(collect, 120);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.at("JobState"), "COMPLETED") << read_text(S / "slurm" / "collect.log");
  // Collect ran as the dependent job: after every task had ended, each having completed.
  int tasks = 0;
  for (const auto& r : job_records(cluster_->root / "log" / "jobcomp.txt")) {
    if (!r.count("ArrayJobId") || r.at("ArrayJobId") != array) continue;
    ++tasks;
    EXPECT_EQ(r.at("JobState"), "COMPLETED") << r.at("ArrayTaskId");
    EXPECT_LE(r.at("EndTime"), c.at("StartTime")) << "task " << r.at("ArrayTaskId") << " ended after collect started";
  }
  EXPECT_EQ(tasks, 4);
  for (const auto& [id, status] : statuses(S)) {
    EXPECT_TRUE(fs::exists(S / "runs" / id / "summary.json")) << id << ": " << read_text(S / "runs" / id / "log.txt");
    EXPECT_TRUE(fs::last_write_time(S / "runs" / id / "summary.json") <= fs::last_write_time(S / "summary.json")) << id;
  }
  ASSERT_TRUE(fs::exists(S / "study.csv"));
  EXPECT_TRUE(fs::exists(S / "report.html"));

  // Bit for bit the local back end's numbers: every column but the run's wall clock.
  const CsvTable slurm_csv = read_csv(S / "study.csv"), local_csv = read_csv(L / "study.csv");
  ASSERT_EQ(slurm_csv.columns, local_csv.columns);
  ASSERT_EQ(slurm_csv.size(), 4u);
  ASSERT_EQ(local_csv.size(), 4u);
  const std::size_t seconds = slurm_csv.column("run_seconds");
  for (std::size_t i = 0; i < slurm_csv.size(); ++i) {
    EXPECT_EQ(slurm_csv.rows[i][slurm_csv.column("status")], "complete");
    for (std::size_t j = 0; j < slurm_csv.columns.size(); ++j)
      if (j != seconds) {
        EXPECT_EQ(slurm_csv.rows[i][j], local_csv.rows[i][j]) << slurm_csv.rows[i][0] << " " << slurm_csv.columns[j];
      }
  }

  const Shell status = biax("study status " + S.string());
  ASSERT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("4 cells: 4 done, 0 running, 0 pending, 0 failed"), std::string::npos) << status.out;
  // The same command once everything is done: nothing submitted, the results collected here.
  const Shell again = biax(study_command(S));
  ASSERT_EQ(again.exit_code, 0) << again.out;
  for (const auto& [id, status] : statuses(S)) EXPECT_EQ(status, "reused") << id;
  EXPECT_EQ(jobs_json(S)["submissions"].size(), 1u);
}

TEST_F(SlurmStudy, ACancelledTaskIsTheOnlyOneResubmittedAndResumesFromItsCheckpoint) {
  ASSERT_TRUE(up_) << "the Slurm cluster did not start: " << cluster_->error;
  const fs::path S = *dir_ / "F";
  // Checkpoints every ~0.1 s, so that a task cancelled part-way has one.
  const std::string command = study_command(S, "--set output.checkpoint_minutes=0.002");
  Shell r = biax(command);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  nlohmann::json jobs = jobs_json(S);
  ASSERT_EQ(jobs["submissions"].size(), 1u);
  const std::string array = jobs["submissions"][0]["array_job"], collect = jobs["submissions"][0]["collect_job"];

  // The same command while the tasks are queued or running: nothing is submitted twice.
  r = biax(command);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(jobs_json(S)["submissions"].size(), 1u) << r.out;
  for (const auto& [id, status] : statuses(S)) EXPECT_TRUE(status == "submitted" || status == "reused") << id << " " << status;

  // Cancel the first task seen part-way (a checkpoint, no summary).
  std::string victim, task;
  const auto t0 = Clock::now();
  while (victim.empty() && Clock::now() - t0 < std::chrono::seconds(60)) {
    for (std::size_t k = 0; k < jobs["submissions"][0]["tasks"].size(); ++k) {
      const std::string id = jobs["submissions"][0]["tasks"][k];
      if (fs::exists(S / "runs" / id / "checkpoint" / "protocol.json") && !fs::exists(S / "runs" / id / "summary.json")) {
        victim = id;
        task = array + "_" + std::to_string(k);
        break;
      }
    }
    if (victim.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(victim.empty()) << "no task was seen part-way";
  ASSERT_EQ(shell("scancel " + task).exit_code, 0);
  ASSERT_FALSE(wait_for_job(collect, 120).empty());  // afterany: collect runs after a cancelled task too
  ASSERT_FALSE(fs::exists(S / "runs" / victim / "summary.json")) << "the cancel came after " << victim << " had finished";

  // biax study status names it, with its log's last line (Slurm's cancel message).
  const Shell status = biax("study status " + S.string());
  ASSERT_EQ(status.exit_code, 2) << status.out;  // incomplete
  EXPECT_NE(status.out.find("INCOMPLETE: 1 failed"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("3 done, 0 running, 0 pending, 1 failed"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("failed: " + victim + " (task " + task), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("CANCELLED"), std::string::npos) << status.out;

  // The same command again: only that cell is submitted, and it resumes.
  r = biax(command);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const auto& [id, s] : statuses(S)) EXPECT_EQ(s, id == victim ? "submitted" : "reused") << id;
  jobs = jobs_json(S);
  ASSERT_EQ(jobs["submissions"].size(), 2u);
  EXPECT_EQ(jobs["submissions"][1]["tasks"], nlohmann::json::array({victim}));
  const JobRecord c = wait_for_job(jobs["submissions"][1]["collect_job"], 120);
  ASSERT_FALSE(c.empty());
  EXPECT_TRUE(fs::exists(S / "runs" / victim / "summary.json")) << read_text(S / "runs" / victim / "log.txt");
  const std::string log = read_text(S / "runs" / victim / "log.txt");
  EXPECT_NE(log.find("CANCELLED"), std::string::npos) << log;
  EXPECT_NE(log.find("resuming"), std::string::npos) << log;
  EXPECT_NE(log.find("biax simulate --resume"), std::string::npos) << log;
  const CsvTable results = read_csv(S / "study.csv");
  ASSERT_EQ(results.size(), 4u);
  for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results.rows[i][results.column("status")], "complete") << results.rows[i][0];
}

// No cluster needed: --dry-run writes both scripts with the options asked for and submits nothing.
TEST(SlurmScripts, ADryRunWritesTheScriptsAndSubmitsNothing) {
  const fs::path dir = biax::testing::temp_path("slurm_dry");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "study.toml") << kSlurmStudy;
  const fs::path S = dir / "S";
  const Shell r = shell(std::string(BIAX_BINARY) + " -q study " + (dir / "study.toml").string() +
                        " --backend slurm --dry-run --partition short --time 00:20:00 --cpus-per-task 2 --max-parallel 3 --requeue --out " +
                        S.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("dry run"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 new written into the scripts (dry run: nothing started)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("started,"), std::string::npos) << r.out;  // not "4 started"
  const std::string array = read_text(S / "slurm" / "study_array.sbatch"), collect = read_text(S / "slurm" / "collect.sbatch");
  for (const char* line : {"#SBATCH --array=0-3%3\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --time=00:20:00\n",
                           "#SBATCH --partition=short\n", "#SBATCH --requeue\n", "#SBATCH --open-mode=append\n"})
    EXPECT_NE(array.find(line), std::string::npos) << line << " in:\n" << array;
  EXPECT_NE(array.find("ARGS=(simulate --resume \"$DIR\")"), std::string::npos);
  EXPECT_EQ(array.find("--set"), std::string::npos);  // input.toml holds the configuration
  EXPECT_NE(collect.find("study collect '" + fs::absolute(S).string() + "'"), std::string::npos) << collect;
  EXPECT_FALSE(fs::exists(S / "slurm" / "jobs.json"));
  // Each run is prepared with the task's cpus as its threads.
  EXPECT_NE(read_text(S / "runs" / "disk_19.6kPa_walls_s3" / "input.toml").find("threads = 2"), std::string::npos);
  const CsvTable runs = read_csv(S / "runs.csv");
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs.rows[i][runs.column("status")], "pending");
  // `study status` of a folder that is not a study says so.
  biax::testing::expect_one_line_error(biax::testing::run_biax("study status " + dir.string(), dir),
                                       "expected a folder of `biax study` (runs.csv and study.json), it is not one");
  // Options of the Slurm back end are refused on the local one.
  biax::testing::expect_one_line_error(
      biax::testing::run_biax("study " + (dir / "study.toml").string() + " --time 00:20:00 --out " + (dir / "X").string(), dir),
      "only with --backend slurm");
  fs::remove_all(dir);
}

// Issue 28, item 20: every value written into the scripts is checked first. A newline in a
// partition or a study's name put a shell command ahead of the #SBATCH lines; a space ended a
// directive early; an impossible time went to sbatch. Each is refused in one line, nothing made.
TEST(SlurmScripts, ValuesThatWouldBreakTheScriptsAreRefused) {
  const fs::path dir = biax::testing::temp_path("slurm_bad");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "study.toml") << kSlurmStudy;
  std::string named = kSlurmStudy;
  const std::string tiny_name = "name = \"tiny_slurm\"";
  named.replace(named.find(tiny_name), tiny_name.size(), "name = \"x\\necho INJECTED\"");  // TOML's \n: a newline
  std::ofstream(dir / "named.toml") << named;
  const std::string study = (dir / "study.toml").string(), out = " --out " + (dir / "S").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"study " + study + " --backend slurm --dry-run --partition $'short\\necho INJECTED'" + out, "--partition"},
      {"study " + study + " --backend slurm --dry-run --partition 'short queue'" + out, "--partition"},
      {"study " + study + " --backend slurm --dry-run --time 1-99:99:99" + out, "--time"},
      {"study " + study + " --backend slurm --dry-run --time 12:75" + out, "--time"},
      {"study " + (dir / "named.toml").string() + " --backend slurm --dry-run" + out, "study.name"},
  };
  for (const auto& [args, needle] : cases) {
    SCOPED_TRACE(args);
    const Shell r = shell("bash -c \"" + std::string(BIAX_BINARY) + " -q " + args + "\"");
    EXPECT_NE(r.exit_code, 0) << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("INJECTED\n"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "S")) << "something was made";
  }
  // Slurm's other formats are taken: D-H, M:S.
  for (const char* t : {"2-12", "30:00", "90"}) {
    const Shell r = shell(std::string(BIAX_BINARY) + " -q study " + study + " --backend slurm --dry-run --time " + t + out);
    EXPECT_EQ(r.exit_code, 0) << t << ": " << r.out;
    fs::remove_all(dir / "S");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::study
