// Checkpoint: serializeCheckpoint/deserializeCheckpoint restores a System bit for bit (particles in storage order,
// box strain, step count, neighbour list), continuing both gives identical trajectories and forces (boundary and
// SLLOD driving), writeCheckpointFile streams the same bytes, and damaged files are refused with an InputError.
#include <gtest/gtest.h>
#include <zlib.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "jamflow/checkpoint.hpp"
#include "jamflow/files.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

template <class T>
bool bitEqual(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool bitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

void expectSameState(System& a, System& b) {
  Particles& pa = a.particles();
  Particles& pb = b.particles();
  const auto ra = pa.realArrays(), rb = pb.realArrays();
  for (std::size_t k = 0; k < ra.size(); ++k) EXPECT_TRUE(bitEqual(*ra[k], *rb[k])) << "real array " << k;
  const auto ia = pa.intArrays(), ib = pb.intArrays();
  for (std::size_t k = 0; k < ia.size(); ++k) EXPECT_TRUE(bitEqual(*ia[k], *ib[k])) << "image array " << k;
  EXPECT_TRUE(bitEqual(pa.id, pb.id));
  EXPECT_EQ(a.stepCount(), b.stepCount());
  EXPECT_TRUE(bitEqual(a.box().strain(), b.box().strain()));
  EXPECT_TRUE(bitEqual(a.box().offset(), b.box().offset()));
  const auto la = a.neighborList().state(), lb = b.neighborList().state();
  EXPECT_EQ(la.stride, lb.stride);
  EXPECT_TRUE(bitEqual(la.build_strain, lb.build_strain));
  EXPECT_EQ(la.builds, lb.builds);
  EXPECT_TRUE(bitEqual(la.count, lb.count));
  EXPECT_TRUE(bitEqual(la.index, lb.index));
  EXPECT_TRUE(bitEqual(la.near, lb.near));
  EXPECT_TRUE(bitEqual(la.filter.travel, lb.filter.travel));
  EXPECT_TRUE(bitEqual(la.filter.strain, lb.filter.strain));
  EXPECT_EQ(la.filter.steps_since_partition, lb.filter.steps_since_partition);
  EXPECT_EQ(la.filter.off, lb.filter.off);
}

Config smallConfig(const char* driving = "boundary") {
  Config cfg;
  cfg.driving = driving;
  cfg.n = 500;
  cfg.phi = 0.639;
  cfg.dispersity = "bi";
  cfg.rate = 0.05;
  cfg.dt = 0.02;
  return cfg;
}

RunState sampleRunState(const Config& cfg) {
  RunState run;
  run.config_toml = cfg.toToml();
  run.start_strain = 0.125;
  run.samples.assign(3 * ThermoSample::kFields, 0.0);
  for (std::size_t k = 0; k < run.samples.size(); ++k) run.samples[k] = 0.1 * static_cast<double>(k) - 1.0 / 3.0;
  for (int l = 0; l < kLayers; ++l) run.layer_sum[l] = l * 1e-3 - 1.0 / 7.0;
  run.layer_samples = 17;
  run.thermo_bytes = 123456;
  run.frames = 9;
  run.wall_seconds = 3.25;
  run.analysis = {1.0, -2.5, 1e-300};
  run.thermo_without_order = true;  // the flag round-trips too
  return run;
}

class CheckpointRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(CheckpointRoundTrip, BitForBitAndContinuesIdentically) {
  const Config cfg = smallConfig(GetParam());
  System a(cfg);
  // Random overlapping positions (no FIRE, to keep the test fast): the damped dynamics pushes the particles apart,
  // so the list is rebuilt often.
  Particles& p = a.particles();
  const double L = a.box().length();
  std::mt19937_64 rng(1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = test::uniform01(rng) * L;
    p.y[i] = test::uniform01(rng) * L;
    p.z[i] = test::uniform01(rng) * L;
  }
  a.setUniformShearVelocities();
  for (std::size_t i = 0; i < p.size(); ++i) p.vy[i] += 0.05 * test::uniformPM(rng);
  a.evaluateForces(false);
  for (int s = 0; s < 157; ++s) a.step(s % 10 == 0);
  ASSERT_GT(a.neighborList().builds(), 1u);
  const RunState run = sampleRunState(cfg);
  const std::string bytes = serializeCheckpoint(a, run);
  EXPECT_EQ(checkpointConfig(bytes, "mem"), cfg.toToml());

  System b(cfg);
  RunState back;
  deserializeCheckpoint(bytes, "mem", b, back);
  expectSameState(a, b);
  EXPECT_EQ(back.config_toml, run.config_toml);
  EXPECT_TRUE(bitEqual(back.start_strain, run.start_strain));
  EXPECT_TRUE(bitEqual(back.samples, run.samples));
  EXPECT_EQ(0, std::memcmp(back.layer_sum.data(), run.layer_sum.data(), sizeof(run.layer_sum)));
  EXPECT_EQ(back.layer_samples, run.layer_samples);
  EXPECT_EQ(back.thermo_bytes, run.thermo_bytes);
  EXPECT_EQ(back.frames, run.frames);
  EXPECT_EQ(back.wall_seconds, run.wall_seconds);
  EXPECT_EQ(back.thermo_without_order, run.thermo_without_order);
  EXPECT_TRUE(bitEqual(back.analysis, run.analysis));
  // Serialising the restored system gives the same bytes, and so does the streamed file writer.
  EXPECT_EQ(serializeCheckpoint(b, back), bytes);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("jamflow_unit_ck_" + std::to_string(::getpid()) + "_" + GetParam() + ".bin"))
                               .string();
  writeCheckpointFile(path, a, run);
  {
    std::ifstream in(path, std::ios::binary);
    const std::string on_disk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(on_disk, bytes);
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove(path);

  // Continue both: identical trajectories, forces and measures (including list rebuilds on the way).
  const std::size_t builds_before = a.neighborList().builds();
  for (int s = 0; s < 300; ++s) {
    const ContactMeasures ma = a.step(s % 7 == 0);
    const ContactMeasures mb = b.step(s % 7 == 0);
    ASSERT_TRUE(bitEqual(ma.dissipation, mb.dissipation)) << "step " << s;
    ASSERT_TRUE(bitEqual(ma.elastic[3], mb.elastic[3]));
  }
  EXPECT_GT(a.neighborList().builds(), builds_before) << "the continuation should cross a rebuild";
  expectSameState(a, b);
  EXPECT_TRUE(bitEqual(a.particles().fx, b.particles().fx));
  EXPECT_TRUE(bitEqual(a.particles().fz, b.particles().fz));
}

INSTANTIATE_TEST_SUITE_P(Driving, CheckpointRoundTrip, ::testing::Values("boundary", "sllod"),
                         [](const ::testing::TestParamInfo<const char*>& pinfo) { return std::string(pinfo.param); });

// Empty blocks (an analysis switched off, or the empty parts of a streamed analysis state) add nothing to the
// CRC: zlib would take the null data() of an empty vector as "return the initial value" and reset it. The
// streamed analysis block gives the bytes of the copied one.
TEST(Checkpoint, EmptyAndStreamedBlocksKeepTheChecksum) {
  EXPECT_EQ(crc32(nullptr, 0, 0x1234abcdu), 0x1234abcdu);
  const Config cfg = smallConfig("boundary");
  System sys(cfg);
  sys.initialiseRandom(3, true);
  RunState copied = sampleRunState(cfg);
  copied.analysis = {1.0, 2.0, 3.0, 4.0};
  RunState streamed = copied;
  streamed.analysis.clear();
  streamed.stream_analysis_size = 4;
  streamed.stream_analysis = [](const std::function<void(const double*, std::size_t)>& sink) {
    const std::vector<double> empty, a = {1.0, 2.0}, b = {3.0, 4.0};
    sink(empty.data(), 0);
    sink(a.data(), 2);
    sink(empty.data(), 0);
    sink(b.data(), 2);
  };
  RunState none = copied;
  none.analysis.clear();
  const std::string dir = ::testing::TempDir();
  const std::string pc = dir + "/ckpt_copied.bin", ps = dir + "/ckpt_streamed.bin", pn = dir + "/ckpt_none.bin";
  writeCheckpointFile(pc, sys, copied);
  writeCheckpointFile(ps, sys, streamed);
  writeCheckpointFile(pn, sys, none);
  auto slurp = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(ps), slurp(pc)) << "streamed and copied analysis blocks give the same file";
  for (const std::string& path : {pc, pn}) {
    System back(cfg);
    RunState run;
    EXPECT_NO_THROW(deserializeCheckpoint(slurp(path), path, back, run)) << path;
  }
  for (const std::string& path : {pc, ps, pn}) std::remove(path.c_str());
}

TEST(Checkpoint, DamagedFilesAreRefused) {
  const Config cfg = smallConfig();
  System a(cfg);
  Particles& p = a.particles();
  const double L = a.box().length();
  std::mt19937_64 rng(3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = test::uniform01(rng) * L;
    p.y[i] = test::uniform01(rng) * L;
    p.z[i] = test::uniform01(rng) * L;
  }
  a.evaluateForces(false);
  const std::string bytes = serializeCheckpoint(a, sampleRunState(cfg));
  auto expectRefused = [&](const std::string& data, const char* what, System& into) {
    RunState r;
    try {
      deserializeCheckpoint(data, "ck.bin", into, r);
      ADD_FAILURE() << "no error for: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("ck.bin"), std::string::npos) << e.what();
    }
  };
  System b(cfg);
  std::string bad = bytes;
  bad[bad.size() / 2] ^= 0x10;
  expectRefused(bad, "checksum", b);
  expectRefused(bytes.substr(0, bytes.size() - 5), "truncated", b);
  expectRefused(bytes.substr(0, 10), "truncated", b);
  bad = bytes;
  bad[0] = 'X';
  expectRefused(bad, "bad magic", b);
  bad = bytes;
  bad[8] = 9;  // format version 9
  expectRefused(bad, "newer jamflow", b);
  // A system of another size cannot take the state.
  Config other = cfg;
  other.n = 600;
  System c(other);
  expectRefused(bytes, "array length", c);
  EXPECT_THROW(checkpointConfig(bytes.substr(0, bytes.size() - 1), "ck.bin"), InputError);
}

TEST(Checkpoint, Format2ThermoSamplesAreWidened) {
  // A format-2 checkpoint: thermo samples of 18 values and no flag at the end. Made from a current one by
  // dropping the flag and rewriting the header (version, payload size, CRC-32).
  const Config cfg = smallConfig();
  System a(cfg);
  a.initialiseRandom(5, true);
  RunState run = sampleRunState(cfg);
  run.thermo_without_order = false;
  run.samples.assign(2 * ThermoSample::kFieldsWithoutOrder, 0.0);
  for (std::size_t k = 0; k < run.samples.size(); ++k) run.samples[k] = static_cast<double>(k);
  const std::string v3 = serializeCheckpoint(a, run);
  constexpr std::size_t kHeaderBytes = 28;
  std::string payload = v3.substr(kHeaderBytes, v3.size() - kHeaderBytes - 8);
  std::string v2 = v3.substr(0, kHeaderBytes) + payload;
  const std::uint32_t version = 2;
  const std::uint64_t size = payload.size();
  const auto crc = static_cast<std::uint32_t>(
      ::crc32(0L, reinterpret_cast<const Bytef*>(payload.data()), static_cast<uInt>(payload.size())));
  std::memcpy(v2.data() + 8, &version, 4);
  std::memcpy(v2.data() + 16, &size, 8);
  std::memcpy(v2.data() + 24, &crc, 4);
  System b(cfg);
  RunState back;
  deserializeCheckpoint(v2, "ck.bin", b, back);
  ASSERT_EQ(back.samples.size(), 2u * ThermoSample::kFields);
  EXPECT_TRUE(back.thermo_without_order);
  for (int row = 0; row < 2; ++row)
    for (int f = 0; f < ThermoSample::kFields; ++f) {
      const double v = back.samples[static_cast<std::size_t>(row * ThermoSample::kFields + f)];
      if (f < ThermoSample::kFieldsWithoutOrder) {
        EXPECT_EQ(v, static_cast<double>(row * ThermoSample::kFieldsWithoutOrder + f));
      } else {
        EXPECT_TRUE(std::isnan(v));
      }
    }
  // Its thermo.csv rows keep the old columns; a new run's have the two more.
  ThermoSample t = ThermoSample::fromArray(back.samples.data());
  auto commas = [](const std::string& x) { return std::count(x.begin(), x.end(), ','); };
  EXPECT_EQ(commas(t.csvRow(false)), commas(ThermoSample::csvHeader(false)));
  EXPECT_EQ(commas(t.csvRow(true)), commas(ThermoSample::csvHeader(true)));
  EXPECT_EQ(commas(t.csvRow(true)), commas(t.csvRow(false)) + 2);
  t.q6 = 0.5745;
  EXPECT_NE(t.csvRow(true).find(",0.574500,nan\n"), std::string::npos) << t.csvRow(true);
}

}  // namespace
}  // namespace jamflow
