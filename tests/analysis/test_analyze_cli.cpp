// `jamflow analyze` on the command line: a real (tiny) run analysed in place and elsewhere, and clear
// one-line errors (exit 2) for missing or corrupt trajectories and for foreign output directories.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string err;
};

Result run(const std::string& args) {
  const fs::path errfile = fs::temp_directory_path() / ("jamflow_analyze_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(JAMFLOW_BIN) + " " + args + " 2> " + errfile.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(errfile);
  std::stringstream ss;
  ss << in.rdbuf();
  fs::remove(errfile);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

class AnalyzeCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = fs::temp_directory_path() / ("jamflow_analyze_cli_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    const Result r = run("run --quiet -o " + (base_ / "run").string() +
                         " --set system.n=300 --set shear.rate=0.1 --set run.warmup_strain=0.02 --set run.strain=0.06"
                         " --set output.snapshot_every=0.02 --set output.checkpoint_every=0");
    ASSERT_EQ(r.code, 0) << r.err;
    // The run's own H(r) and S_m(k), before any analyze rewrites them in place.
    run_hr_ = slurp(base_ / "run" / "hr.csv");
    run_sk_ = slurp(base_ / "run" / "sk.csv");
  }
  static void TearDownTestSuite() { fs::remove_all(base_); }
  static fs::path base_;
  static std::string run_hr_, run_sk_;
};
fs::path AnalyzeCli::base_;
std::string AnalyzeCli::run_hr_, AnalyzeCli::run_sk_;

// The inode of a file: analyze writes atomically (a new file renamed over the old), so a new inode says that
// the file was written again, not merely left alone.
ino_t inode(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? st.st_ino : 0;
}

}  // namespace

TEST_F(AnalyzeCli, RunWritesDynamicsFiles) {
  const fs::path d = base_ / "run";
  for (const char* f : {"vacf.csv", "msd.csv", "hr.csv", "snapshot_first.png", "snapshot_last.png", "summary.json"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  const std::string s = slurp(d / "summary.json");
  for (const char* key : {"\"tau\"", "\"tau_int\"", "\"D\"", "\"D_y\"", "\"D_z\"", "\"l_c\"", "\"xi\"", "\"xi_k\"",
                          "\"chi_m\"", "\"q6\"", "\"layering\"", "\"ordered\""})
    EXPECT_NE(s.find(key), std::string::npos) << key;
  // The ordering monitor in thermo.csv: q6 and layering on the first row and every order interval, nan between.
  std::istringstream thermo(slurp(d / "thermo.csv"));
  std::string line;
  std::getline(thermo, line);
  EXPECT_EQ(line.substr(line.size() - 12), ",q6,layering");
  int finite = 0, rows = 0;
  while (std::getline(thermo, line)) {
    const auto c2 = line.rfind(','), c1 = line.rfind(',', c2 - 1);
    const std::string q6 = line.substr(c1 + 1, c2 - c1 - 1);
    ++rows;
    if (q6 == "nan") continue;
    ++finite;
    EXPECT_LT(std::strtod(q6.c_str(), nullptr), 0.15) << line;
    if (rows == 1) {
      EXPECT_GT(std::strtod(q6.c_str(), nullptr), 0.0);
    }
  }
  EXPECT_GE(finite, 1);
  EXPECT_LT(finite, rows);
}

TEST_F(AnalyzeCli, InPlaceTouchesOnlyItsOwnFiles) {
  const fs::path d = base_ / "run";
  const std::string summary = slurp(d / "summary.json"), config = slurp(d / "config.toml"),
                    thermo = slurp(d / "thermo.csv"), vacf = slurp(d / "vacf.csv");
  ASSERT_FALSE(run_hr_.empty());
  ASSERT_FALSE(run_sk_.empty());
  const ino_t hr_before = inode(d / "hr.csv"), sk_before = inode(d / "sk.csv");
  const Result r = run("analyze --quiet " + d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(d / "summary.json"), summary);
  EXPECT_EQ(slurp(d / "config.toml"), config);
  EXPECT_EQ(slurp(d / "thermo.csv"), thermo);
  EXPECT_EQ(slurp(d / "vacf.csv"), vacf);
  EXPECT_TRUE(fs::exists(d / "analysis.json"));
  EXPECT_TRUE(fs::exists(d / "frame_0003.png"));  // the last frame (4 frames, the first in the warm-up)
  // In place, analyze rewrites hr.csv and sk.csv (new files), and from the same frames they are the run's own,
  // byte for byte.
  EXPECT_NE(inode(d / "hr.csv"), hr_before);
  EXPECT_NE(inode(d / "sk.csv"), sk_before);
  EXPECT_EQ(slurp(d / "hr.csv"), run_hr_);
  EXPECT_EQ(slurp(d / "sk.csv"), run_sk_);
}

TEST_F(AnalyzeCli, RecomputedHrMatchesTheRun) {
  const fs::path d = base_ / "run", out = base_ / "re";
  const Result r = run("analyze --quiet " + d.string() + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(out / "hr.csv"), run_hr_);  // the run's, not a copy an earlier in-place analyze wrote
  EXPECT_EQ(slurp(out / "sk.csv"), run_sk_);
  const std::string a = slurp(out / "analysis.json");
  EXPECT_NE(a.find("\"frames\": 3"), std::string::npos) << a;
  // The snapshot members are the run's own (same frames, same code; the trajectory stores the particles in id
  // order, the run in storage order, so sums differ in the last bits: the OZ fit's χ_m moved by 1e-8).
  const std::string s = slurp(d / "summary.json");
  const auto member = [](const std::string& text, const std::string& key) {
    const auto at = text.find(key);
    return at == std::string::npos ? std::string() : text.substr(at, text.find('\n', at) - at);
  };
  const auto mean = [&](const std::string& text, const std::string& key) {
    const std::string m = member(text, key);
    const auto at = m.find("\"mean\": ");
    return at == std::string::npos ? NAN : std::strtod(m.c_str() + at + 8, nullptr);
  };
  for (const char* key : {"\"xi\"", "\"xi_amp\"", "\"xi_offset\"", "\"xi_zero\"", "\"xi_k\"", "\"chi_m\"", "\"q6\"",
                          "\"layering\""}) {
    ASSERT_FALSE(member(s, key).empty()) << key;
    const double want = mean(s, key), got = mean(a, key);
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(got)) << key;
    } else {
      EXPECT_NEAR(got, want, 1e-6 * std::fabs(want)) << key;
    }
  }
  EXPECT_EQ(member(a, "\"ordered\""), member(s, "\"ordered\""));
  // Rerunning into an earlier analyze output is allowed.
  EXPECT_EQ(run("analyze --quiet " + d.string() + " -o " + out.string()).code, 0);
}

TEST_F(AnalyzeCli, TrajectoryFileGoesToANewDirectory) {
  const fs::path copy = base_ / "elsewhere.h5";
  fs::copy_file(base_ / "run" / "trajectory.h5", copy, fs::copy_options::overwrite_existing);
  const Result r = run("analyze --quiet " + copy.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(base_ / "elsewhere-analysis" / "hr.csv"));
  const std::string a = slurp(base_ / "elsewhere-analysis" / "analysis.json");
  EXPECT_NE(a.find("\"frames\": 4"), std::string::npos) << a;  // no config: every frame
}

TEST_F(AnalyzeCli, RefusesForeignOutputDirectory) {
  const fs::path foreign = base_ / "foreign";
  fs::create_directories(foreign);
  std::ofstream(foreign / "notes.txt") << "keep me\n";
  const Result r = run("analyze " + (base_ / "run").string() + " -o " + foreign.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(slurp(foreign / "notes.txt"), "keep me\n");
}

TEST_F(AnalyzeCli, MissingTrajectoryIsOneLineExit2) {
  const fs::path empty = base_ / "empty";
  fs::create_directories(empty);
  const Result r = run("analyze " + empty.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("trajectory"), std::string::npos) << r.err;
  EXPECT_EQ(run("analyze " + (base_ / "does-not-exist").string()).code, 2);
}

TEST_F(AnalyzeCli, CorruptTrajectoryIsOneLineExit2) {
  const fs::path bad = base_ / "bad";
  fs::create_directories(bad);
  std::ofstream(bad / "trajectory.h5") << "this is not an HDF5 file\n";
  std::ofstream(bad / "config.toml") << "[system]\nn = 300\n";
  const Result r = run("analyze " + bad.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  // Truncated copy of a real trajectory.
  const std::string full = slurp(base_ / "run" / "trajectory.h5");
  std::ofstream(bad / "trajectory.h5", std::ios::binary) << full.substr(0, full.size() / 3);
  const Result t = run("analyze " + bad.string());
  EXPECT_EQ(t.code, 2);
  EXPECT_EQ(lines(t.err), 1) << t.err;
}
