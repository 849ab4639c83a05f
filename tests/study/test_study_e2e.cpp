// End to end through the CLI on a tiny study (N = 500, two rates, short strains, one thread per run):
//   - an uninterrupted study A;
//   - study B interrupted by SIGINT while its second point runs (exit 130), then --resume → the same
//     summary.csv as A apart from the timing columns (runs resume bit for bit);
//   - --resume of a finished study runs nothing; without --resume an existing study is refused (exit 2);
//   - --dry-run lists the points with their status; an empty grid is exit 2;
//   - figures (when /usr/bin/python3 has matplotlib): all five, .png and .pdf, with the dynamics files absent.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  std::string path;
  TempDir() {
    std::string t = (fs::temp_directory_path() / "jamflow-study-e2e-XXXXXX").string();
    path = ::mkdtemp(t.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int waitExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

int run(const std::vector<std::string>& args, const std::string& log) { return waitExit(spawn(args, log)); }

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// summary.csv without the timing columns (wall_seconds, ns_per_particle_step), which differ between runs.
std::string withoutTiming(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  std::vector<std::size_t> drop;
  bool header = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string c;
    std::istringstream ls(line);
    while (std::getline(ls, c, ',')) cells.push_back(c);
    if (header) {
      for (std::size_t i = 0; i < cells.size(); ++i)
        if (cells[i] == "wall_seconds" || cells[i] == "ns_per_particle_step") drop.push_back(i);
      header = false;
    }
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (std::find(drop.begin(), drop.end(), i) == drop.end()) out += cells[i] + ",";
    out += "\n";
  }
  return out;
}

const char* kStudy = R"(# tiny end-to-end study
[run]
dt = 0.02
[output]
thermo_every = 0.01
checkpoint_every = 0.05
snapshot_every = 0
[study]
rates = [1e-2, 1e-1]
sizes = [500]
seeds = [1]
strains = [0.6, 0.3]
warmup_strains = [0.2, 0.2]
[study.fss]
bootstrap = 0
)";

}  // namespace

TEST(StudyEndToEnd, InterruptAndResumeGiveTheSameSummary) {
  TempDir tmp;
  const std::string bin = JAMFLOW_BIN_PATH;
  const std::string study = tmp.path + "/tiny.toml";
  std::ofstream(study) << kStudy;
  const std::string log = tmp.path + "/log.txt";
  const std::string A = tmp.path + "/A", B = tmp.path + "/B";

  ASSERT_EQ(run({bin, "study", study, "-o", A, "--threads", "1", "--no-figures", "--quiet"}, log), 0) << slurp(log);
  ASSERT_TRUE(fs::exists(A + "/summary.csv"));
  ASSERT_TRUE(fs::exists(A + "/exponents.json"));
  ASSERT_TRUE(fs::exists(A + "/N500_seed1/rate1e-01/summary.json"));
  ASSERT_TRUE(fs::exists(A + "/N500_seed1/rate1e-02/config.toml"));
  const std::string ref = slurp(A + "/summary.csv");
  EXPECT_EQ(std::count(ref.begin(), ref.end(), '\n'), 3);

  // B: interrupt while the second (lower-rate) point runs.
  const pid_t pid = spawn({bin, "study", study, "-o", B, "--threads", "1", "--no-figures"}, log);
  ASSERT_GT(pid, 0);
  const std::string ckpt = B + "/N500_seed1/rate1e-02/checkpoint.bin";
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(ckpt) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGINT);
  const int rc = waitExit(pid);
  ASSERT_EQ(rc, 130) << "the interruption did not land while the point ran (finished too early?)\n" << slurp(log);
  EXPECT_FALSE(fs::exists(B + "/N500_seed1/rate1e-02/summary.json"));
  EXPECT_FALSE(fs::exists(B + "/summary.csv"));
  EXPECT_TRUE(fs::exists(B + "/N500_seed1/rate1e-01/summary.json"));

  // Without --resume the existing study is refused; with it, the partial point resumes.
  EXPECT_EQ(run({bin, "study", study, "-o", B, "--threads", "1", "--no-figures", "--quiet"}, log), 2);
  ASSERT_EQ(run({bin, "study", study, "-o", B, "--threads", "1", "--no-figures", "--resume"}, log), 0) << slurp(log);
  EXPECT_EQ(withoutTiming(slurp(B + "/summary.csv")), withoutTiming(ref));

  // A finished study resumes to the same outputs without running anything.
  const auto mtime = fs::last_write_time(B + "/N500_seed1/rate1e-02/summary.json");
  ASSERT_EQ(run({bin, "study", study, "-o", B, "--threads", "1", "--no-figures", "--resume", "--quiet"}, log), 0);
  EXPECT_EQ(fs::last_write_time(B + "/N500_seed1/rate1e-02/summary.json"), mtime);
  EXPECT_EQ(withoutTiming(slurp(B + "/summary.csv")), withoutTiming(ref));

  // Dry run of the finished study: every point "done", the speed taken from its summaries (no calibration).
  const std::string dry = tmp.path + "/dry.txt";
  ASSERT_EQ(run({bin, "study", study, "-o", B, "--threads", "1", "--dry-run"}, dry), 0) << slurp(dry);
  const std::string d = slurp(dry);
  EXPECT_NE(d.find("N500_seed1/rate1e-01"), std::string::npos) << d;
  EXPECT_NE(d.find("done"), std::string::npos) << d;
  EXPECT_NE(d.find("finished points"), std::string::npos) << d;
  EXPECT_EQ(d.find("to run"), std::string::npos) << d;
}

TEST(StudyEndToEnd, InterruptDuringStartUpStopsThePointEarly) {
  // SIGINT while the first point is still building its packing (before its run loop) must not be lost.
  TempDir tmp;
  const std::string bin = JAMFLOW_BIN_PATH;
  const std::string study = tmp.path + "/long.toml";
  std::ofstream(study) << "[output]\ncheckpoint_every = 0.1\nsnapshot_every = 0\n"
                          "[study]\nrates = [1e-2]\nsizes = [500]\nstrains = 2\nwarmup_strains = 0\n";
  const std::string log = tmp.path + "/log.txt";
  const std::string S = tmp.path + "/S";
  const pid_t pid = spawn({bin, "study", study, "-o", S, "--threads", "1", "--no-figures"}, log);
  ASSERT_GT(pid, 0);
  const std::string pdir = S + "/N500_seed1/rate1e-02";
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(pdir) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGINT);
  EXPECT_EQ(waitExit(pid), 130) << slurp(log);
  EXPECT_FALSE(fs::exists(pdir + "/summary.json")) << "the point ran to its end (10000 steps) despite SIGINT";
  ASSERT_EQ(run({bin, "study", study, "-o", S, "--threads", "1", "--no-figures", "--resume", "--quiet"}, log), 0)
      << slurp(log);
  EXPECT_TRUE(fs::exists(pdir + "/summary.json"));
}

TEST(StudyEndToEnd, DryRunAndBadInput) {
  TempDir tmp;
  const std::string bin = JAMFLOW_BIN_PATH;
  const std::string study = tmp.path + "/tiny.toml";
  std::ofstream(study) << kStudy;
  const std::string out = tmp.path + "/out.txt";
  ASSERT_EQ(run({bin, "study", study, "-o", tmp.path + "/S", "--dry-run", "--speed", "60"}, out), 0) << slurp(out);
  const std::string d = slurp(out);
  EXPECT_NE(d.find("to run"), std::string::npos) << d;
  EXPECT_NE(d.find("2e+06"), std::string::npos) << d;  // 500 x 4000 particle-steps at 1e-2
  EXPECT_NE(d.find("estimated wall time"), std::string::npos) << d;
  EXPECT_FALSE(fs::exists(tmp.path + "/S"));  // a dry run writes nothing

  // Calibrated (no --speed) under --jobs auto on 2 threads: the calibration also runs on 2 threads and the
  // estimate says what they gained.
  ASSERT_EQ(run({bin, "study", study, "-o", tmp.path + "/S", "--dry-run", "--threads", "2"}, out), 0) << slurp(out);
  const std::string c = slurp(out);
  EXPECT_NE(c.find("with 2 threads"), std::string::npos) << c;
  EXPECT_NE(c.find("on 2 threads against one, measured: N = "), std::string::npos) << c;
  EXPECT_FALSE(fs::exists(tmp.path + "/S"));

  const std::string empty = tmp.path + "/empty.toml";
  std::ofstream(empty) << "[study]\nrates = []\nsizes = [500]\n";
  const std::string err = tmp.path + "/err.txt";
  EXPECT_EQ(run({bin, "study", empty, "-o", tmp.path + "/E"}, err), 2);
  EXPECT_NE(slurp(err).find("study.rates is empty"), std::string::npos) << slurp(err);
  EXPECT_EQ(run({bin, "study", tmp.path + "/missing.toml", "-o", tmp.path + "/E"}, err), 2);
  EXPECT_EQ(run({bin, "study", study, "-o", tmp.path + "/E", "--jobs", "0"}, err), 2);
  EXPECT_EQ(run({bin, "study", study, "-o", tmp.path + "/E", "--jobs", "two"}, err), 2);
  EXPECT_NE(slurp(err).find("must be 'auto' or a number"), std::string::npos) << slurp(err);
}

TEST(StudyEndToEnd, AutoJobsRepackCoresAndKeepTheBits) {
  // Two chains, N = 500 (short) and N = 2500 (long): under --jobs auto on 2 cores the small chain's core goes
  // to the large point once the small chain is done (it steps on 2 threads), and every thermo.csv is
  // byte-identical to a one-job, one-thread study of the same file.
  TempDir tmp;
  const std::string bin = JAMFLOW_BIN_PATH;
  const std::string study = tmp.path + "/two.toml";
  std::ofstream(study) << "[run]\ndt = 0.02\n[output]\ncheckpoint_every = 0\nsnapshot_every = 0\n"
                          "[study]\nrates = [1e-1]\nsizes = [2500, 500]\nstrains = 1.0\nwarmup_strains = 0.1\n";
  const std::string log = tmp.path + "/log.txt";
  ASSERT_EQ(run({bin, "study", study, "-o", tmp.path + "/A", "--threads", "2", "--no-figures"}, log), 0) << slurp(log);
  EXPECT_NE(slurp(log).find("--jobs auto (2 workers on 2 cores)"), std::string::npos) << slurp(log);
  ASSERT_EQ(run({bin, "study", study, "-o", tmp.path + "/B", "--jobs", "1", "--threads", "1", "--no-figures"}, log), 0)
      << slurp(log);
  for (const char* point : {"/N2500_seed1/rate1e-01", "/N500_seed1/rate1e-01"}) {
    const std::string a = slurp(tmp.path + "/A" + point + "/thermo.csv");
    EXPECT_FALSE(a.empty()) << point;
    EXPECT_EQ(a, slurp(tmp.path + "/B" + point + "/thermo.csv")) << point;
  }
  // The large point stepped on 2 threads once the core was its (whether it kept them is its probe's measured
  // choice, thread_probe.hpp).
  const std::string big = slurp(tmp.path + "/A/N2500_seed1/rate1e-01/summary.json");
  EXPECT_NE(big.find("\"2\": "), std::string::npos) << big;
  const std::string small = slurp(tmp.path + "/A/N500_seed1/rate1e-01/summary.json");
  EXPECT_NE(small.find("\"threads\": 1"), std::string::npos) << small;
}

TEST(StudyEndToEnd, FiguresFromATinyStudy) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with matplotlib not available";
  TempDir tmp;
  const std::string bin = JAMFLOW_BIN_PATH;
  const std::string study = tmp.path + "/tiny.toml";
  // Two sizes and two seeds, run as two concurrent jobs: the finite-size and seed-averaging paths.
  std::ofstream(study) << "[run]\ndt = 0.02\n[output]\ncheckpoint_every = 0\nsnapshot_every = 0\n"
                          "[study]\nrates = [1e-1, 5e-2]\nsizes = [500, 700]\nseeds = [1, 2]\n"
                          "strains = 0.2\nwarmup_strains = 0.1\n[study.fss]\nbootstrap = 5\n";
  const std::string log = tmp.path + "/log.txt";
  const std::string S = tmp.path + "/S";
  ASSERT_EQ(run({bin, "study", study, "-o", S, "--jobs", "2", "--threads", "2", "--figures-script",
                 std::string(JAMFLOW_SOURCE_DIR) + "/scripts/figures.py"},
                log),
            0)
      << slurp(log);
  for (const char* f : {"fig1", "fig2", "fig3", "fig4", "fig5"})
    for (const char* ext : {".png", ".pdf"})
      EXPECT_TRUE(fs::exists(S + "/figures/" + f + ext)) << f << ext << "\n" << slurp(log);
  const std::string csv = slurp(S + "/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
}
