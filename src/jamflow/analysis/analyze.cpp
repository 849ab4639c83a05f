// `jamflow analyze` (see analyze.hpp).
#include "jamflow/analysis/analyze.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "jamflow/format.hpp"
#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/picture.hpp"
#include "jamflow/analysis/snapshot_analysis.hpp"
#include "jamflow/box.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/trajectory.hpp"

namespace fs = std::filesystem;

namespace jamflow::analysis {

namespace {


std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<int>(c));
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// Frames to picture: at most `count` of `used`, evenly spaced, first and last included.
std::set<std::size_t> pictureFrames(std::size_t used, int count) {
  std::set<std::size_t> out;
  if (used == 0 || count <= 0) return out;
  const auto c = std::min<std::size_t>(used, static_cast<std::size_t>(count));
  if (c == 1) return {used - 1};
  for (std::size_t k = 0; k < c; ++k) out.insert(k * (used - 1) / (c - 1));
  return out;
}

}  // namespace

int analyzeCommand(const AnalyzeOptions& opts) {
  if (opts.source.empty()) throw InputError("analyze: missing run directory or trajectory file");
  if (opts.pictures < 0) throw InputError(fmt::format("analyze: --pictures {} must be >= 0", opts.pictures));
  std::error_code ec;
  const fs::path src(opts.source);
  if (!fs::exists(src, ec)) throw InputError(fmt::format("analyze: '{}' does not exist", opts.source));
  const bool src_is_dir = fs::is_directory(src, ec);
  const fs::path traj = src_is_dir ? src / "trajectory.h5" : src;
  const bool is_run = src_is_dir && fs::exists(src / "config.toml", ec);
  if (!fs::exists(traj, ec))
    throw InputError(fmt::format("analyze: no trajectory '{}' (was the run made with output.snapshot_every > 0?)",
                                 traj.string()));

  // Output directory.
  fs::path out;
  if (!opts.output.empty()) {
    out = opts.output;
  } else if (is_run) {
    out = src;
  } else {
    fs::path base = src_is_dir ? src : src.parent_path() / src.stem();
    if (base.filename().empty()) base = base.parent_path();
    out = base.string() + "-analysis";
  }
  const bool in_place = is_run && fs::exists(out, ec) && fs::equivalent(out, src, ec);
  DirectoryLock lock;  // one writer per directory: in place, a run still writing there stops the analysis
  if (in_place) lock = DirectoryLock(out.string(), "analyze");
  if (!in_place) {
    if (fs::exists(out, ec)) {
      if (!fs::is_directory(out, ec)) throw InputError(fmt::format("analyze: output '{}' is not a directory", out.string()));
      lock = DirectoryLock(out.string(), "analyze");
      if (!directoryEmptyButLock(out.string()) && !fs::exists(out / "analysis.json", ec))
        throw InputError(fmt::format("analyze: output directory '{}' exists and is not an analyze output; choose "
                                     "another with -o",
                                     out.string()));
    }
  }

  // Frames (trajectoryFrameCount throws InputError for a missing or corrupt file).
  const std::uint64_t frames = trajectoryFrameCount(traj.string());
  if (frames == 0) throw InputError(fmt::format("analyze: trajectory '{}' has no frames", traj.string()));
  std::int64_t warmup_steps = -1;
  if (is_run && !opts.all_frames) {
    const Config cfg = loadConfigFile((src / "config.toml").string());
    if (cfg.rate > 0) warmup_steps = cfg.stepsForStrain(cfg.warmup_strain);
  }
  if (!lock.held()) lock = DirectoryLock(out.string(), "analyze");  // creates the new output directory

  SnapshotAnalysis snaps;
  double seconds = 0.0;
  std::size_t particles = 0;
  std::vector<Slab> slabs;  // of every used frame (a few hundred kB each); pictures are chosen at the end
  std::vector<std::uint64_t> used;
  for (std::uint64_t f = 0; f < frames; ++f) {
    const TrajectoryFrame fr = readTrajectoryFrame(traj.string(), f);
    if (warmup_steps >= 0 && fr.step <= warmup_steps) continue;
    const std::size_t n = fr.radius.size();
    if (fr.position.size() != 3 * n || fr.velocity.size() != 3 * n || n == 0 || !(fr.box_length > 0))
      throw InputError(fmt::format("trajectory '{}' is corrupt: frame {} has inconsistent sizes", traj.string(), f));
    if (particles != 0 && n != particles)
      throw InputError(fmt::format("trajectory '{}': frame {} has a different particle count", traj.string(), f));
    particles = n;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> x(n), y(n), z(n), vx(n), vy(n), vz(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = fr.position[3 * i];
      y[i] = fr.position[3 * i + 1];
      z[i] = fr.position[3 * i + 2];
      vx[i] = fr.velocity[3 * i];
      vy[i] = fr.velocity[3 * i + 1];
      vz[i] = fr.velocity[3 * i + 2];
    }
    LeesEdwardsBox box(fr.box_length, fr.shear_rate);
    box.setStrain(fr.offset / fr.box_length);
    if (snaps.snapshots() == 0) snaps = SnapshotAnalysis(*std::max_element(fr.radius.begin(), fr.radius.end()));
    const std::vector<double> m = snaps.add(x, y, z, vx, vy, vz, box);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Slab s = extractSlab(x, y, z, fr.radius, m, fr.box_length);
    s.step = fr.step;
    s.time = fr.time;
    s.offset = fr.offset;
    slabs.push_back(std::move(s));
    used.push_back(f);
  }
  if (used.empty())
    throw InputError(fmt::format("analyze: no frame of '{}' lies after the warm-up (use --all-frames)", traj.string()));
  for (std::size_t u : pictureFrames(used.size(), opts.pictures))
    writeFileAtomically((out / fmt::format("frame_{:04d}.png", used[u])).string(), renderSlabPng(slabs[u]));
  snaps.writeFiles(out.string());
  const ValueError xi = snaps.hr().xi();
  const XiChi k = snaps.sk().estimate();
  const std::string json = fmt::format(
      "{{\n  \"source\": {},\n  \"frames\": {},\n  \"particles\": {},\n  {}\"seconds_per_frame\": {}\n}}\n",
      jsonString(traj.string()), used.size(), particles, snaps.summaryMembers(),
      jsonNumber(seconds / static_cast<double>(used.size()), 10));
  writeFileAtomically((out / "analysis.json").string(), json);
  if (!opts.quiet)
    std::fprintf(stderr, "jamflow: analyzed %zu frame(s) of %s: xi = %.4g +- %.2g, xi_k = %.4g +- %.2g, Q6 = %.3f%s; "
                 "results in %s\n",
                 used.size(), traj.string().c_str(), xi.mean, xi.err, k.xi, k.xi_err, snaps.q6().mean,
                 snaps.ordered() ? " (ORDERED)" : "", out.string().c_str());
  return 0;
}

}  // namespace jamflow::analysis
