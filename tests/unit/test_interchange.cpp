// Interchange (interchange.hpp): a sheared System → LAMMPS data file → import gives the same state bit for bit
// (positions, Lees–Edwards offset, radii, N; velocities to rounding) and the same forces; → GSD to float
// precision; the GSD file layer reads what it writes; configForImport's phi reproduces the file's box length
// exactly; every input the import cannot represent is refused with an InputError naming the problem; an
// existing output file is never overwritten without force.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/gsd_file.hpp"
#include "jamflow/interchange.hpp"
#include "jamflow/system.hpp"

namespace fs = std::filesystem;

namespace jamflow {
namespace {

bool bitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("jamflow-interchange-" + std::to_string(::getpid()) + "-" +
                                                 std::to_string(counter_++))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name), std::ios::binary) << text;
    return file(name);
  }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

Config shearedConfig(const std::string& dispersity, const std::string& driving = "boundary") {
  Config cfg;
  cfg.n = 400;
  cfg.phi = 0.639;
  cfg.dispersity = dispersity;
  cfg.rate = 0.1;  // γ̇L ≈ 0.7: the offset and the velocity jump are large
  cfg.driving = driving;
  return cfg;
}

// A sheared state: random start, then 300 steps (strain 0.6: offset far from 0, particles across every face).
System shearedSystem(const Config& cfg) {
  System sys(cfg);
  sys.initialiseRandom(17, true);
  for (int s = 0; s < 300; ++s) sys.step(false, s == 299);
  sys.settle();
  return sys;
}

// Forces by particle id.
std::vector<double> forcesById(const System& sys) {
  const Particles& p = sys.particles();
  std::vector<double> f(3 * p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto i = static_cast<std::size_t>(p.id[k]);
    f[3 * i] = p.fx[k];
    f[3 * i + 1] = p.fy[k];
    f[3 * i + 2] = p.fz[k];
  }
  return f;
}

InterchangeState throughFile(const InterchangeState& s, ExportFormat f, const TempDir& dir, double fallback_rate) {
  const std::string path = dir.file(std::string("state") + exportExtension(f));
  writeNewFile(path, exportBytes(s, f, "test"), true);
  return readInterchangeFile(path, -1, fallback_rate);
}

class LammpsDataRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(LammpsDataRoundTrip, GivesTheSameStateBitForBitAndTheSameForces) {
  const Config cfg = shearedConfig(GetParam());
  System sys = shearedSystem(cfg);
  const InterchangeState s = stateFromSystem(sys);
  ASSERT_GT(s.offset, 0.0);
  TempDir dir;
  // The file's own shear rate (its title line) converts the velocities, not the fallback.
  InterchangeState back = throughFile(s, ExportFormat::LammpsData, dir, 123.0);
  ASSERT_EQ(back.size(), s.size());
  EXPECT_TRUE(bitEqual(back.box_length, s.box_length));
  EXPECT_TRUE(bitEqual(back.offset, s.offset));
  EXPECT_TRUE(bitEqual(back.shear_rate, s.shear_rate));
  const double jump = s.shear_rate * s.box_length;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(bitEqual(back.position[3 * i + a], s.position[3 * i + a])) << "particle " << i << " axis " << a;
      EXPECT_NEAR(back.velocity[3 * i + a], s.velocity[3 * i + a], 1e-15 * jump) << "particle " << i;
    }
    ASSERT_TRUE(bitEqual(back.radius[i], s.radius[i]));
  }
  // The config of the import: the same system, with the box length bit for bit.
  Config given;
  given.rate = cfg.rate;
  const Config c = configForImport(given, back, {}, "test");
  EXPECT_EQ(c.n, cfg.n);
  EXPECT_EQ(c.dispersity, cfg.dispersity);
  EXPECT_TRUE(bitEqual(c.boxLength(), s.box_length));
  EXPECT_NEAR(c.phi, cfg.phi, 1e-14);
  System imported(c);
  loadInterchangeState(imported, back);
  EXPECT_TRUE(bitEqual(imported.box().offset(), sys.box().offset()));
  // Same forces as the source on the same state (the summation order differs: the list is built anew).
  sys.evaluateForces(false);
  imported.evaluateForces(false);
  const std::vector<double> fa = forcesById(sys), fb = forcesById(imported);
  double fmax = 0.0;
  for (double v : fa) fmax = std::max(fmax, std::abs(v));
  ASSERT_GT(fmax, 0.0);
  for (std::size_t i = 0; i < fa.size(); ++i) ASSERT_NEAR(fb[i], fa[i], 1e-12 * fmax) << "component " << i;
}

INSTANTIATE_TEST_SUITE_P(Dispersity, LammpsDataRoundTrip, ::testing::Values("mono", "bi"));

TEST(Interchange, GsdRoundTripToFloatPrecision) {
  const Config cfg = shearedConfig("bi");
  System sys = shearedSystem(cfg);
  const InterchangeState s = stateFromSystem(sys);
  TempDir dir;
  InterchangeState back = throughFile(s, ExportFormat::Gsd, dir, 123.0);
  ASSERT_EQ(back.size(), s.size());
  const double L = s.box_length;
  EXPECT_NEAR(back.box_length, L, 1e-6 * L);
  EXPECT_TRUE(bitEqual(back.shear_rate, s.shear_rate));  // log/jamflow/shear_rate
  // Δ from the float tilt factor: the folded offsets agree to float precision.
  EXPECT_NEAR(foldedOffset(back.offset, back.box_length), foldedOffset(s.offset, L), 1e-6 * L);
  LeesEdwardsBox box(L, s.shear_rate);
  box.setStrain(s.offset / L);
  for (std::size_t i = 0; i < s.size(); ++i) {
    double d[3];
    for (int a = 0; a < 3; ++a) d[a] = back.position[3 * i + a] - s.position[3 * i + a];
    const int crossing = box.minImage(d[0], d[1], d[2]);  // a coordinate at a face may come back one image away
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(d[a], 0.0, 1e-6 * L) << "particle " << i;
    const double jump = crossing * s.shear_rate * L;
    EXPECT_NEAR(back.velocity[3 * i] + jump - s.velocity[3 * i], 0.0, 1e-6 * s.shear_rate * L) << "particle " << i;
    EXPECT_NEAR(back.velocity[3 * i + 1], s.velocity[3 * i + 1], 1e-6 * s.shear_rate * L);
  }
  Config given;
  given.rate = cfg.rate;
  const Config c = configForImport(given, back, {}, "test");  // snaps 1.4f to 1.4
  EXPECT_EQ(c.dispersity, "bi");
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_TRUE(bitEqual(back.radius[i], s.radius[i]));
  EXPECT_TRUE(bitEqual(c.boxLength(), back.box_length));
}

TEST(Interchange, SllodImportStoresThePeculiarVelocity) {
  const Config cfg = shearedConfig("mono");
  System sys = shearedSystem(cfg);
  const InterchangeState s = stateFromSystem(sys);
  TempDir dir;
  InterchangeState back = throughFile(s, ExportFormat::LammpsData, dir, 0.1);
  Config given;
  given.rate = 0.1;
  given.driving = "sllod";
  const Config c = configForImport(given, back, {}, "test");
  System imported(c);
  loadInterchangeState(imported, back);
  const InterchangeState again = stateFromSystem(imported);
  for (std::size_t i = 0; i < 3 * s.size(); ++i) ASSERT_NEAR(again.velocity[i], s.velocity[i], 1e-14);
}

TEST(Interchange, GsdFileLayerReadsWhatItWrites) {
  gsd::Writer w("test", "hoomd", 1, 4);
  const std::vector<float> a{1.5f, -2.0f, 3.25f, 4.0f, 5.0f, 6.0f};
  const std::vector<std::uint32_t> b{7, 8};
  const double c = 0.125;
  w.add(0, "particles/position", gsd::Type::F32, a, 3);
  w.add(0, "particles/typeid", gsd::Type::U32, b, 1);
  w.add(1, "log/value", gsd::Type::F64, 1, 1, &c);
  TempDir dir;
  const std::string path = dir.write("t.gsd", w.bytes());
  const gsd::Reader r(path);
  EXPECT_EQ(r.schema(), "hoomd");
  EXPECT_EQ(r.application(), "test");
  EXPECT_EQ(r.schemaMajor(), 1u);
  EXPECT_EQ(r.schemaMinor(), 4u);
  EXPECT_EQ(r.frames(), 2u);
  const gsd::Reader::Chunk* pos = r.find(0, "particles/position");
  ASSERT_NE(pos, nullptr);
  EXPECT_EQ(pos->rows, 2u);
  EXPECT_EQ(pos->cols, 3u);
  const std::vector<double> v = r.readAsDouble(*pos, "particles/position");
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(v[i], a[i]);
  EXPECT_EQ(r.find(1, "particles/position"), nullptr);
  EXPECT_EQ(r.find(0, "log/value"), nullptr);
  ASSERT_NE(r.find(1, "log/value"), nullptr);
  EXPECT_EQ(r.readAsDouble(*r.find(1, "log/value"), "log/value").at(0), 0.125);
  EXPECT_EQ(r.find(0, "no/such"), nullptr);
  // Damaged files: a wrong magic number, a cut file, an index entry pointing past the end.
  std::string bytes = w.bytes();
  std::string bad = bytes;
  bad[0] = 'x';
  EXPECT_THROW(gsd::Reader(dir.write("magic.gsd", bad)), InputError);
  EXPECT_THROW(gsd::Reader(dir.write("cut.gsd", bytes.substr(0, bytes.size() - 70))), InputError);
  EXPECT_THROW(gsd::Reader(dir.write("short.gsd", bytes.substr(0, 100))), InputError);
}

// Every box length a jamflow config gives comes back bit for bit (so a jamflow state round-trips exactly); any
// other length (another program's box) comes back to within an ulp, the nearest the box-length formula gives.
TEST(Interchange, ConfigForImportReproducesTheBoxLength) {
  std::mt19937_64 rng(7);
  int exact = 0;
  for (int k = 0; k < 2000; ++k) {
    InterchangeState s;
    const std::size_t n = 100 + rng() % 5000;
    const bool bi = k % 2 == 1;
    s.radius.assign(n, 0.5);
    if (bi)
      for (std::size_t i = 1; i < n; i += 2) s.radius[i] = 0.7;
    s.position.assign(3 * n, 0.0);
    s.velocity.assign(3 * n, 0.0);
    Config source;
    source.n = static_cast<std::int64_t>(n);
    source.dispersity = bi ? "bi" : "mono";
    source.phi = 0.5 + 0.2 * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    s.box_length = source.boxLength();
    const Config c = configForImport(Config{}, s, {}, "test");
    ASSERT_TRUE(bitEqual(c.boxLength(), s.box_length)) << "n " << n << " L " << s.box_length;
    s.box_length *= 1.0 + 1e-9 * static_cast<double>(rng() % 1000);  // an arbitrary length near it
    const Config d = configForImport(Config{}, s, {}, "test");
    ASSERT_LE(std::abs(d.boxLength() - s.box_length), std::nextafter(s.box_length, 1e300) - s.box_length)
        << "n " << n << " L " << s.box_length;
    exact += d.boxLength() == s.box_length;
  }
  EXPECT_GT(exact, 1000);  // most lengths are reachable exactly
}

// Runs the import of a file with the given text; returns the InputError's message ("" if none).
std::string importError(const TempDir& dir, const std::string& name, const std::string& text, std::int64_t frame = -1,
                        const std::vector<std::string>& stated = {}, Config given = Config{}) {
  const std::string path = dir.write(name, text);
  try {
    InterchangeState s = readInterchangeFile(path, frame, 0.1);
    configForImport(given, s, stated, path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string dataFile(const std::string& box, const std::string& atoms_header, const std::string& atom_lines,
                     const std::string& extra = "") {
  return "title\n\n2 atoms\n1 atom types\n\n" + box + "\n" + atoms_header + "\n\n" + atom_lines + extra;
}

TEST(Interchange, ImportRefusesWhatItCannotRepresent) {
  TempDir dir;
  const std::string cube = "0 8 xlo xhi\n0 8 ylo yhi\n0 8 zlo zhi\n";
  const std::string two = "1 1 1 1.909859317102744 1 1 1\n2 1 1 1.909859317102744 2 1 1\n";
  // A good file first (so that each case below fails for its own reason).
  EXPECT_EQ(importError(dir, "good.data", dataFile(cube + "1.5 0 0 xy xz yz\n", "Atoms # sphere", two)), "");
  struct Case {
    const char* name;
    std::string text;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"noncubic", dataFile("0 8 xlo xhi\n0 9 ylo yhi\n0 8 zlo zhi\n", "Atoms # sphere", two), "not cubic"},
      {"xz", dataFile(cube + "1 0.5 0 xy xz yz\n", "Atoms # sphere", two), "xz = 0.5"},
      {"yz", dataFile(cube + "0 0 0.25 xy xz yz\n", "Atoms # sphere", two), "yz = 0.25"},
      {"style", dataFile(cube, "Atoms # atomic", "1 1 1 1 1\n2 1 2 1 1\n"), "atom style 'atomic'"},
      {"columns", dataFile(cube, "Atoms", "1 1 1 1 1\n2 1 2 1 1\n"), "5 columns in Atoms"},
      {"no_atoms", "title\n\n2 atoms\n\n" + cube + "\nMasses\n\n1 1\n", "no Atoms section"},
      {"count", dataFile(cube, "Atoms # sphere", "1 1 1 1.909859317102744 1 1 1\n"), "the header says 2 atoms"},
      {"duplicate", dataFile(cube, "Atoms # sphere", "1 1 1 1.909859317102744 1 1 1\n1 1 1 1.909859317102744 2 1 1\n"),
       "appears twice"},
      {"diameter", dataFile(cube, "Atoms # sphere", "1 1 2 0.238732414637843 1 1 1\n2 1 1 1.909859317102744 3 1 1\n"),
       "diameter 2"},
      {"mass", dataFile(cube, "Atoms # sphere", "1 1 1 1 1 1 1\n2 1 1 1.909859317102744 3 1 1\n"), "mass 0.52"},
      {"velocities", dataFile(cube, "Atoms # sphere", two, "\nVelocities\n\n1 0 0 0 0 0 0\n"),
       "Velocities section has 1 lines for 2 atoms"},
      {"number", dataFile(cube, "Atoms # sphere", "1 1 1 1.909859317102744 1 1 1\n2 1 1 1.909859317102744 x 1 1\n"),
       "'x' is not a number"},
      {"section", dataFile(cube, "Atoms # sphere", two, "\nFoo Bar\n\n1 2\n"), "unknown section 'Foo Bar'"},
      {"no_box", "title\n\n2 atoms\n\nAtoms # sphere\n\n" + two, "no 'xlo xhi' line"},
  };
  for (const Case& c : cases) {
    const std::string msg = importError(dir, std::string(c.name) + ".data", c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": got '" << msg << "'";
    EXPECT_EQ(msg.find('\n'), std::string::npos) << c.name << ": one line";
  }
  // --frame on a data file; explicit system keys that conflict with the file.
  const std::string good = dataFile(cube, "Atoms # sphere", two);
  EXPECT_NE(importError(dir, "f.data", good, 0).find("--frame applies to GSD files only"), std::string::npos);
  Config given;
  given.n = 3;
  EXPECT_NE(importError(dir, "n.data", good, -1, {"system.n"}, given).find("system.n = 3 conflicts"), std::string::npos);
  EXPECT_EQ(importError(dir, "n2.data", good, -1, {}, given), "");  // not stated: the file decides
  given = Config{};
  given.dispersity = "bi";
  EXPECT_NE(importError(dir, "d.data", good, -1, {"system.dispersity"}, given).find("system.dispersity"),
            std::string::npos);
  given = Config{};
  given.phi = 0.5;
  EXPECT_NE(importError(dir, "p.data", good, -1, {"system.phi"}, given).find("system.phi = 0.5 conflicts"),
            std::string::npos);

  // GSD: a 2D frame, a non-cubic box, a tilt in xz, a frame out of range, another schema.
  auto gsdText = [](std::uint8_t dims, std::vector<float> box, const char* schema = "hoomd") {
    gsd::Writer w("test", schema, 1, 4);
    const std::uint32_t n = 2;
    const std::vector<float> pos{0, 0, 0, 1, 0, 0};
    w.add(0, "configuration/dimensions", gsd::Type::U8, 1, 1, &dims);
    w.add(0, "configuration/box", gsd::Type::F32, box, 1);
    w.add(0, "particles/N", gsd::Type::U32, 1, 1, &n);
    w.add(0, "particles/position", gsd::Type::F32, pos, 3);
    return w.bytes();
  };
  EXPECT_EQ(importError(dir, "good.gsd", gsdText(3, {8, 8, 8, 0.1f, 0, 0})), "");
  EXPECT_NE(importError(dir, "2d.gsd", gsdText(2, {8, 8, 0, 0, 0, 0})).find("two-dimensional"), std::string::npos);
  EXPECT_NE(importError(dir, "box.gsd", gsdText(3, {8, 9, 8, 0, 0, 0})).find("not cubic"), std::string::npos);
  EXPECT_NE(importError(dir, "xz.gsd", gsdText(3, {8, 8, 8, 0, 0.5f, 0})).find("xz = 0.5"), std::string::npos);
  EXPECT_NE(importError(dir, "frame.gsd", gsdText(3, {8, 8, 8, 0, 0, 0}), 3).find("--frame 3 is out of range"),
            std::string::npos);
  EXPECT_NE(importError(dir, "schema.gsd", gsdText(3, {8, 8, 8, 0, 0, 0}, "other")).find("schema 'other'"),
            std::string::npos);
}

TEST(Interchange, WriteNewFileNeverOverwrites) {
  TempDir dir;
  const std::string path = dir.file("out.data");
  writeNewFile(path, "first", false);
  EXPECT_THROW(writeNewFile(path, "second", false), InputError);
  EXPECT_EQ(readFile(path), "first");
  writeNewFile(path, "third", true);
  EXPECT_EQ(readFile(path), "third");
  EXPECT_THROW(writeNewFile(dir.file("missing/out.data"), "x", false), InputError);
  for (const auto& e : fs::directory_iterator(fs::path(path).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace jamflow
