// Interchange formats (interchange.hpp, docs/interchange.md): writers of GSD, LAMMPS data and dump, extended XYZ;
// readers of GSD and LAMMPS data files; the import of a read state into a run.
#include "jamflow/interchange.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "jamflow/box.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/gsd_file.hpp"

namespace fs = std::filesystem;

namespace jamflow {

namespace {

// ---- shared conventions ----

// The distinct diameters in increasing order: particle type k (LAMMPS type k + 1, GSD/XYZ name 'A' + k).
std::vector<double> diameterTypes(const InterchangeState& s) {
  std::set<double> d;
  for (double r : s.radius) d.insert(2.0 * r);
  return {d.begin(), d.end()};
}
std::vector<std::uint32_t> typeIds(const InterchangeState& s, const std::vector<double>& types) {
  std::vector<std::uint32_t> id(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    id[i] = static_cast<std::uint32_t>(std::lower_bound(types.begin(), types.end(), 2.0 * s.radius[i]) - types.begin());
  return id;
}
std::string typeName(std::size_t k) {
  return k < 26 ? std::string(1, static_cast<char>('A' + k)) : fmt::format("T{}", k);
}

// A comment value without double quotes (they delimit the XYZ comment value) or line breaks (the LAMMPS
// title is one line).
std::string quoteFree(std::string t) {
  for (char& ch : t)
    if (ch == '"' || ch == '\n' || ch == '\r') ch = '\'';
  return t;
}

double rateOf(const InterchangeState& s) { return std::isfinite(s.shear_rate) ? s.shear_rate : 0.0; }

// x moved by whole box lengths into the tilted cell of the lattice {(L,0,0), (xy,L,0), (0,0,L)} at height y:
// [xy y / L, L + xy y / L) for y in [0, L) (the same periodic image: the x period is L at every height).
double intoTiltedCell(double x, double y, double xy, double L) {
  return x - L * std::floor((x - xy * y / L) / L);
}

// A strain whose Lees–Edwards offset (box.hpp: γ L mod L) is `offset` bit for bit; γ = Δ/L rounds, so the
// neighbouring doubles are tried too (the nearest one is kept if none is exact: off by an ulp at most).
double strainForOffset(double L, double offset) {
  LeesEdwardsBox box(L, 0.0);
  const double s0 = offset / L;
  double up = s0, down = s0;
  for (int k = 0; k < 64; ++k) {
    box.setStrain(up);
    if (box.offset() == offset) return up;
    box.setStrain(down);
    if (box.offset() == offset) return down;
    up = std::nextafter(up, 2.0);
    down = std::nextafter(down, -2.0);
  }
  return s0;
}

// Δ (any real) into [0, L).
double offsetInBox(double delta, double L) {
  double o = std::fmod(delta, L);
  if (o < 0) o += L;
  if (o >= L) o -= L;
  return o;
}

// ---- writers ----

using Buffer = fmt::memory_buffer;

std::string lammpsData(const InterchangeState& s, const std::string& title) {
  const double L = s.box_length, xy = foldedOffset(s.offset, L), rate = rateOf(s);
  const std::vector<double> types = diameterTypes(s);
  const std::vector<std::uint32_t> tid = typeIds(s, types);
  Buffer b;
  auto out = std::back_inserter(b);
  // The first line is free text for LAMMPS; jamflow's reader takes shear_rate= from it.
  fmt::format_to(out, "LAMMPS data file (atom_style sphere, units lj) from jamflow{}{}; shear_rate={} strain={} "
                      "time={} step={}; velocities: lab frame, streaming profile shear_rate*(y-ylo)\n\n",
                 title.empty() ? "" : ": ", quoteFree(title), rate, s.strain, s.time, s.step);
  fmt::format_to(out, "{} atoms\n{} atom types\n\n", s.size(), types.size());
  fmt::format_to(out, "0 {:.17g} xlo xhi\n0 {:.17g} ylo yhi\n0 {:.17g} zlo zhi\n{:.17g} 0 0 xy xz yz\n\n", L, L, L, xy);
  // Density 6/(π d³): mass 1 for every diameter, as in jamflow. Positions as jamflow stores them, in [0, L)³
  // (LAMMPS maps them into its tilted cell on reading); image flags 0 (jamflow's crossing counts are not carried).
  fmt::format_to(out, "Atoms # sphere\n\n");
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = 2.0 * s.radius[i];
    fmt::format_to(out, "{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} 0 0 0\n", i + 1, tid[i] + 1, d,
                   6.0 / (std::numbers::pi * d * d * d), s.position[3 * i], s.position[3 * i + 1], s.position[3 * i + 2]);
  }
  fmt::format_to(out, "\nVelocities\n\n");
  for (std::size_t i = 0; i < s.size(); ++i)
    fmt::format_to(out, "{} {:.17g} {:.17g} {:.17g} 0 0 0\n", i + 1, s.velocity[3 * i] + rate * s.position[3 * i + 1],
                   s.velocity[3 * i + 1], s.velocity[3 * i + 2]);
  return fmt::to_string(b);
}

std::string lammpsDump(const InterchangeState& s) {
  const double L = s.box_length, xy = foldedOffset(s.offset, L), rate = rateOf(s);
  const std::vector<double> types = diameterTypes(s);
  const std::vector<std::uint32_t> tid = typeIds(s, types);
  Buffer b;
  auto out = std::back_inserter(b);
  // Triclinic bounds as LAMMPS writes them: the bounding box of the tilted cell, then the tilt factors.
  fmt::format_to(out, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS xy xz yz pp pp pp\n", s.step,
                 s.size());
  fmt::format_to(out, "{:.17g} {:.17g} {:.17g}\n0 {:.17g} 0\n0 {:.17g} 0\n", std::min(0.0, xy), L + std::max(0.0, xy),
                 xy, L, L);
  fmt::format_to(out, "ITEM: ATOMS id type diameter x y z vx vy vz\n");
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double x = s.position[3 * i], y = s.position[3 * i + 1], z = s.position[3 * i + 2];
    fmt::format_to(out, "{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i + 1, tid[i] + 1,
                   2.0 * s.radius[i], intoTiltedCell(x, y, xy, L), y, z, s.velocity[3 * i] + rate * y,
                   s.velocity[3 * i + 1], s.velocity[3 * i + 2]);
  }
  return fmt::to_string(b);
}

std::string extendedXyz(const InterchangeState& s, const std::string& title) {
  const double L = s.box_length, xy = foldedOffset(s.offset, L), rate = rateOf(s);
  const std::vector<double> types = diameterTypes(s);
  const std::vector<std::uint32_t> tid = typeIds(s, types);
  Buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "{}\n", s.size());
  fmt::format_to(out,
                 "Lattice=\"{0:.17g} 0 0 {1:.17g} {0:.17g} 0 0 0 {0:.17g}\" Origin=\"0 0 0\" "
                 "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3 pbc=\"T T T\" Time={2} Step={3} "
                 "Strain={4} ShearRate={5} LeesEdwardsOffset={6:.17g} Comment=\"{7}\"\n",
                 L, xy, s.time, s.step, s.strain, rate, s.offset, quoteFree(title));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double x = s.position[3 * i], y = s.position[3 * i + 1], z = s.position[3 * i + 2];
    fmt::format_to(out, "{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", typeName(tid[i]),
                   intoTiltedCell(x, y, xy, L), y, z, s.radius[i], s.velocity[3 * i] + rate * (y - 0.5 * L),
                   s.velocity[3 * i + 1], s.velocity[3 * i + 2]);
  }
  return fmt::to_string(b);
}

// GSD, schema "hoomd" 1.4: HOOMD's box is centred on 0 with the tilt factor xy = Δ'/L; positions are shifted by
// −L/2 and wrapped into that tilted cell (in double, then rounded to float: a coordinate that rounds onto the
// upper face +L/2 is moved to its periodic image at −L/2). Velocities: the lab frame ṙ = v + γ̇ y_hoomd e_x, the
// streaming profile of a box centred on 0, which is jamflow's ṙ. log/jamflow/* keep the exact double values.
std::string gsdFile(const InterchangeState& s) {
  const double L = s.box_length, h = 0.5 * L, dprime = foldedOffset(s.offset, L), t = dprime / L, rate = rateOf(s);
  const float hf = static_cast<float>(h);
  const std::size_t n = s.size();
  std::vector<float> pos(3 * n), vel(3 * n), diameter(n);
  for (std::size_t i = 0; i < n; ++i) {
    double x = s.position[3 * i] - h, y = s.position[3 * i + 1] - h, z = s.position[3 * i + 2] - h;
    if (static_cast<float>(y) >= hf) {  // the image one box down: y − L, x − Δ'
      y -= L;
      x -= dprime;
    }
    if (static_cast<float>(z) >= hf) z -= L;
    x -= L * std::floor((x - t * y) / L + 0.5);
    if (static_cast<float>(x - t * y) >= hf) x -= L;
    pos[3 * i] = static_cast<float>(x);
    pos[3 * i + 1] = static_cast<float>(y);
    pos[3 * i + 2] = static_cast<float>(z);
    vel[3 * i] = static_cast<float>(s.velocity[3 * i] + rate * y);
    vel[3 * i + 1] = static_cast<float>(s.velocity[3 * i + 1]);
    vel[3 * i + 2] = static_cast<float>(s.velocity[3 * i + 2]);
    diameter[i] = static_cast<float>(2.0 * s.radius[i]);
  }
  const std::vector<double> types = diameterTypes(s);
  const std::vector<std::uint32_t> tid = typeIds(s, types);
  std::size_t width = 0;
  for (std::size_t k = 0; k < types.size(); ++k) width = std::max(width, typeName(k).size() + 1);
  std::vector<std::int8_t> names(types.size() * width, 0);
  for (std::size_t k = 0; k < types.size(); ++k) {
    const std::string nm = typeName(k);
    std::copy(nm.begin(), nm.end(), names.begin() + static_cast<std::ptrdiff_t>(k * width));
  }
  using gsd::Type;
  gsd::Writer w("jamflow", "hoomd", 1, 4);
  const std::uint64_t step = static_cast<std::uint64_t>(std::max<std::int64_t>(0, s.step));
  const std::uint8_t dims = 3;
  const std::uint32_t count = static_cast<std::uint32_t>(n);
  const float lf = static_cast<float>(L);
  const float box[6] = {lf, lf, lf, static_cast<float>(t), 0.0f, 0.0f};
  w.add(0, "configuration/step", Type::U64, 1, 1, &step);
  w.add(0, "configuration/dimensions", Type::U8, 1, 1, &dims);
  w.add(0, "configuration/box", Type::F32, 6, 1, box);
  w.add(0, "particles/N", Type::U32, 1, 1, &count);
  w.add(0, "particles/types", Type::I8, types.size(), static_cast<std::uint32_t>(width), names.data());
  w.add(0, "particles/typeid", Type::U32, tid, 1);
  w.add(0, "particles/diameter", Type::F32, diameter, 1);
  w.add(0, "particles/position", Type::F32, pos, 3);
  w.add(0, "particles/velocity", Type::F32, vel, 3);
  for (const auto& [name, value] : {std::pair{"log/jamflow/shear_rate", rate}, std::pair{"log/jamflow/strain", s.strain},
                                    std::pair{"log/jamflow/time", s.time},
                                    std::pair{"log/jamflow/lees_edwards_offset", s.offset}})
    w.add(0, name, Type::F64, 1, 1, &value);
  return w.bytes();
}

// ---- readers ----

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InputError(fmt::format("--from '{}': {}", path, what));
}

// Checks the box (cubic, tilt only in xy) and returns L.
double checkBox(const std::string& path, double lx, double ly, double lz, double xz, double yz, double rel_tol) {
  if (!(lx > 0) || !(ly > 0) || !(lz > 0) || !std::isfinite(lx + ly + lz))
    fail(path, fmt::format("box lengths {:.10g} x {:.10g} x {:.10g} are not positive", lx, ly, lz));
  if (std::abs(ly - lx) > rel_tol * lx || std::abs(lz - lx) > rel_tol * lx)
    fail(path, fmt::format("the box is not cubic ({:.10g} x {:.10g} x {:.10g}): jamflow simulates a cubic box", lx, ly,
                           lz));
  if (!(std::abs(xz) <= 1e-12 * lx) || !(std::abs(yz) <= 1e-12 * lx))
    fail(path, fmt::format("tilt xz = {:.10g}, yz = {:.10g}: jamflow shears in the xy plane only (xz = yz = 0 needed)",
                           xz, yz));
  return lx;
}

// Fills s.position (wrapped into [0, L)³ by the Lees–Edwards box) from positions relative to the box origin.
void placeParticles(InterchangeState& s, std::vector<double> rel) {
  const double L = s.box_length;
  LeesEdwardsBox box(L, 0.0);
  box.setStrain(strainForOffset(L, s.offset));
  s.offset = box.offset();
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrapPeculiar(rel[3 * i], rel[3 * i + 1], rel[3 * i + 2], ix, iy, iz);
  }
  s.position = std::move(rel);
}

void requireFinite(const std::string& path, const std::vector<double>& v, const char* what) {
  for (double x : v)
    if (!std::isfinite(x)) fail(path, fmt::format("a {} is not a finite number", what));
}

InterchangeState readGsd(const std::string& path, std::int64_t frame, double fallback_rate) {
  const gsd::Reader r(path);
  if (r.schema() != "hoomd")
    fail(path, fmt::format("GSD schema '{}': jamflow reads HOOMD-blue's schema 'hoomd'", r.schema()));
  if (r.schemaMajor() != 1)
    fail(path, fmt::format("hoomd schema version {}.{}: jamflow reads 1.x", r.schemaMajor(), r.schemaMinor()));
  const std::uint64_t frames = r.frames();
  if (frames == 0) fail(path, "the GSD file has no frames");
  if (frame < -1 || (frame >= 0 && static_cast<std::uint64_t>(frame) >= frames))
    fail(path, fmt::format("--frame {} is out of range: the file has {} frame{} (0..{}; default the last)", frame,
                           frames, frames == 1 ? "" : "s", frames - 1));
  const std::uint64_t k = frame < 0 ? frames - 1 : static_cast<std::uint64_t>(frame);
  // The hoomd schema: a chunk missing from frame k is frame 0's, or else the schema's default.
  auto chunk = [&](const std::string& name) {
    const gsd::Reader::Chunk* c = r.find(k, name);
    return c ? c : r.find(0, name);
  };
  auto read = [&](const std::string& name, std::uint64_t rows, std::uint32_t cols) -> std::vector<double> {
    const gsd::Reader::Chunk* c = chunk(name);
    if (!c) return {};
    if (c->rows * c->cols != rows * cols)
      fail(path, fmt::format("chunk {} of frame {} holds {} x {} values, expected {} x {}", name, k, c->rows, c->cols,
                             rows, cols));
    return r.readAsDouble(*c, name);
  };
  const std::vector<double> dims = read("configuration/dimensions", 1, 1);
  std::vector<double> box = read("configuration/box", 6, 1);
  if (box.empty()) box = {1, 1, 1, 0, 0, 0};
  if ((!dims.empty() && dims[0] != 3) || box[2] == 0)
    fail(path, fmt::format("frame {} is two-dimensional (configuration/dimensions = {}): jamflow simulates 3D", k,
                           dims.empty() ? 2.0 : dims[0]));
  const double L = checkBox(path, box[0], box[1], box[2], box[4], box[5], 1e-6);
  const std::vector<double> nv = read("particles/N", 1, 1);
  const auto n = static_cast<std::size_t>(nv.empty() || !(nv[0] >= 0.0 && nv[0] < 1e12) ? 0.0 : nv[0]);
  if (n < 2) fail(path, fmt::format("frame {} has {} particles: jamflow needs at least 2", k, n));
  std::vector<double> pos = read("particles/position", n, 3);
  if (pos.empty()) fail(path, fmt::format("frame {} has no particles/position", k));
  std::vector<double> diameter = read("particles/diameter", n, 1);
  if (diameter.empty()) diameter.assign(n, 1.0);  // the schema's default
  const std::vector<double> vel = read("particles/velocity", n, 3);
  const std::vector<double> rate_v = read("log/jamflow/shear_rate", 1, 1);
  requireFinite(path, pos, "position");
  requireFinite(path, diameter, "diameter");
  requireFinite(path, vel, "velocity");

  InterchangeState s;
  s.box_length = L;
  s.offset = offsetInBox(box[3] * L, L);  // the tilt factor times L
  s.shear_rate = !rate_v.empty() && std::isfinite(rate_v[0]) ? rate_v[0] : fallback_rate;
  const std::vector<double> step = read("configuration/step", 1, 1);
  s.step = step.empty() ? 0 : static_cast<std::int64_t>(step[0]);
  if (const std::vector<double> t = read("log/jamflow/time", 1, 1); !t.empty()) s.time = t[0];
  if (const std::vector<double> g = read("log/jamflow/strain", 1, 1); !g.empty()) s.strain = g[0];
  s.radius.resize(n);
  s.velocity.assign(3 * n, 0.0);
  const double h = 0.5 * L;
  for (std::size_t i = 0; i < n; ++i) {
    s.radius[i] = 0.5 * diameter[i];
    // Lab ṙ of a box centred on 0 → fluctuation velocity (at the file's own position, before any wrapping).
    if (!vel.empty()) {
      s.velocity[3 * i] = vel[3 * i] - s.shear_rate * pos[3 * i + 1];
      s.velocity[3 * i + 1] = vel[3 * i + 1];
      s.velocity[3 * i + 2] = vel[3 * i + 2];
    }
    for (int a = 0; a < 3; ++a) pos[3 * i + a] += h;
  }
  placeParticles(s, std::move(pos));
  return s;
}

// ---- LAMMPS data file ----

const char* const kSections[] = {
    "Atoms", "Velocities", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies", "Bonds", "Angles", "Dihedrals",
    "Impropers", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs",
    "BondBond Coeffs", "BondAngle Coeffs", "MiddleBondTorsion Coeffs", "EndBondTorsion Coeffs", "AngleTorsion Coeffs",
    "AngleAngleTorsion Coeffs", "BondBond13 Coeffs", "AngleAngle Coeffs"};

std::string trim(const std::string& t) {
  const auto b = t.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return t.substr(b, t.find_last_not_of(" \t\r\n") - b + 1);
}
std::vector<std::string> split(const std::string& t) {
  std::istringstream in(t);
  return {std::istream_iterator<std::string>(in), std::istream_iterator<std::string>()};
}
bool isSection(const std::string& keyword) {
  return std::any_of(std::begin(kSections), std::end(kSections), [&](const char* s) { return keyword == s; });
}

struct DataParser {
  const std::string& path;
  std::size_t line = 0;
  [[noreturn]] void error(const std::string& what) const { fail(path, fmt::format("line {}: {}", line, what)); }
  double number(const std::string& tok) const {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      error(fmt::format("'{}' is not a number", tok));
    return v;
  }
  long long integer(const std::string& tok) const {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(tok.c_str(), &end, 10);
    if (end == tok.c_str() || *end != '\0' || errno == ERANGE) error(fmt::format("'{}' is not an integer", tok));
    return v;
  }
};

InterchangeState readLammpsData(const std::string& path, std::int64_t frame, double fallback_rate) {
  if (frame != -1) fail(path, "--frame applies to GSD files only; this is a LAMMPS data file (one configuration)");
  std::ifstream in(path);
  if (!in) fail(path, "cannot read the file");
  DataParser p{path};
  std::string raw;
  std::getline(in, raw);  // the title line
  p.line = 1;
  double file_rate = std::numeric_limits<double>::quiet_NaN();
  if (const auto at = raw.find("shear_rate="); at != std::string::npos) {
    const std::vector<std::string> after = split(raw.substr(at + 11));
    const std::string tok = after.empty() ? "" : after.front();
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() && std::isfinite(v)) file_rate = v;
  }
  long long n_atoms = -1;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, xy = 0, xz = 0, yz = 0;
  bool have[3] = {false, false, false};
  struct Atom {
    double d, density, x, y, z;
    std::size_t line;
  };
  std::map<long long, Atom> atoms;
  std::map<long long, std::array<double, 3>> vel;
  bool have_atoms = false, have_velocities = false, in_header = true;
  std::string section;
  while (std::getline(in, raw)) {
    ++p.line;
    const auto hash = raw.find('#');
    const std::string comment = hash == std::string::npos ? "" : trim(raw.substr(hash + 1));
    const std::string text = trim(raw.substr(0, hash));
    if (text.empty()) continue;
    if (std::isalpha(static_cast<unsigned char>(text[0]))) {
      if (!isSection(text)) p.error(fmt::format("unknown section '{}'", text));
      in_header = false;
      section = text;
      if (section == "Atoms") {
        if (have_atoms) p.error("a second Atoms section");
        have_atoms = true;
        if (!comment.empty() && comment != "sphere")
          p.error(fmt::format("atom style '{}' (Atoms # {}): jamflow reads atom_style sphere (id type diameter density "
                              "x y z [ix iy iz])",
                              comment, comment));
      } else if (section == "Velocities") {
        if (have_velocities) p.error("a second Velocities section");
        have_velocities = true;
      }
      continue;
    }
    const std::vector<std::string> tok = split(text);
    if (in_header) {
      auto ends = [&](std::initializer_list<const char*> words) {
        if (tok.size() < words.size()) return false;
        std::size_t k = tok.size() - words.size();
        for (const char* w : words)
          if (tok[k++] != w) return false;
        return true;
      };
      if (ends({"xlo", "xhi"}) || ends({"ylo", "yhi"}) || ends({"zlo", "zhi"})) {
        if (tok.size() != 4) p.error("expected 'lo hi xlo xhi'");
        const int a = tok[2][0] - 'x';
        lo[a] = p.number(tok[0]);
        hi[a] = p.number(tok[1]);
        have[a] = true;
      } else if (ends({"xy", "xz", "yz"})) {
        if (tok.size() != 6) p.error("expected 'xy xz yz xy xz yz'");
        xy = p.number(tok[0]);
        xz = p.number(tok[1]);
        yz = p.number(tok[2]);
      } else if (tok.size() == 2 && tok[1] == "atoms") {
        n_atoms = p.integer(tok[0]);
      } else if (ends({"avec"}) || ends({"bvec"}) || ends({"cvec"}) || ends({"abc", "origin"})) {
        p.error("a general triclinic box (avec, bvec, cvec): jamflow reads the restricted form (xy xz yz)");
      } else {
        p.integer(tok[0]);  // other counts (atom types, bonds, ...): not used by jamflow
      }
      continue;
    }
    if (section == "Atoms") {
      if (tok.size() != 7 && tok.size() != 10)
        p.error(fmt::format("{} columns in Atoms: jamflow reads atom_style sphere (id type diameter density x y z "
                            "[ix iy iz])",
                            tok.size()));
      const long long id = p.integer(tok[0]);
      p.integer(tok[1]);
      Atom a{p.number(tok[2]), p.number(tok[3]), p.number(tok[4]), p.number(tok[5]), p.number(tok[6]), p.line};
      for (std::size_t c = 7; c < tok.size(); ++c) p.integer(tok[c]);  // image flags: not needed (see docs)
      if (!atoms.emplace(id, a).second) p.error(fmt::format("atom id {} appears twice", id));
    } else if (section == "Velocities") {
      if (tok.size() != 7 && tok.size() != 4)
        p.error(fmt::format("{} columns in Velocities: expected id vx vy vz wx wy wz (atom_style sphere)", tok.size()));
      const long long id = p.integer(tok[0]);
      if (!vel.emplace(id, std::array<double, 3>{p.number(tok[1]), p.number(tok[2]), p.number(tok[3])}).second)
        p.error(fmt::format("atom id {} has two velocities", id));
    }
    // other sections (Masses, Pair Coeffs, Bonds, ...): nothing jamflow uses
  }
  if (n_atoms < 0) fail(path, "no 'N atoms' line in the header: not a LAMMPS data file?");
  for (int a = 0; a < 3; ++a)
    if (!have[a]) fail(path, fmt::format("no '{0}lo {0}hi' line in the header", static_cast<char>('x' + a)));
  if (!have_atoms) fail(path, "no Atoms section");
  if (static_cast<long long>(atoms.size()) != n_atoms)
    fail(path, fmt::format("the header says {} atoms, the Atoms section has {}", n_atoms, atoms.size()));
  if (have_velocities && vel.size() != atoms.size())
    fail(path, fmt::format("the Velocities section has {} lines for {} atoms", vel.size(), atoms.size()));
  const double L = checkBox(path, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], xz, yz, 1e-12);
  const std::size_t n = atoms.size();
  if (n < 2) fail(path, fmt::format("{} atoms: jamflow needs at least 2", n));

  InterchangeState s;
  s.box_length = L;
  s.offset = offsetInBox(xy, L);
  s.shear_rate = std::isfinite(file_rate) ? file_rate : fallback_rate;
  s.radius.resize(n);
  s.velocity.assign(3 * n, 0.0);
  std::vector<double> rel(3 * n);
  std::size_t i = 0;
  for (const auto& [id, a] : atoms) {  // particle order = id order
    if (!(a.d > 0)) fail(path, fmt::format("line {}: atom id {} has diameter {:.10g}", a.line, id, a.d));
    const double mass = a.density * std::numbers::pi / 6.0 * a.d * a.d * a.d;
    if (std::abs(mass - 1.0) > 1e-6)
      fail(path, fmt::format("line {}: atom id {} has mass {:.10g} (density {:.10g}, diameter {:.10g}): jamflow's "
                             "particles all have mass 1 (density 6/(pi d^3))",
                             a.line, id, mass, a.density, a.d));
    s.radius[i] = 0.5 * a.d;
    rel[3 * i] = a.x - lo[0];
    rel[3 * i + 1] = a.y - lo[1];
    rel[3 * i + 2] = a.z - lo[2];
    if (have_velocities) {
      const auto v = vel.find(id);
      if (v == vel.end()) fail(path, fmt::format("atom id {} has no line in the Velocities section", id));
      // Lab frame, LAMMPS streaming u = γ̇ (y − ylo) → fluctuation velocity, at the file's own position.
      s.velocity[3 * i] = v->second[0] - s.shear_rate * rel[3 * i + 1];
      s.velocity[3 * i + 1] = v->second[1];
      s.velocity[3 * i + 2] = v->second[2];
    }
    ++i;
  }
  placeParticles(s, std::move(rel));
  return s;
}

}  // namespace

double foldedOffset(double offset, double box_length) {
  return offset > 0.5 * box_length ? offset - box_length : offset;
}

InterchangeState stateFromFrame(const TrajectoryFrame& f) {
  InterchangeState s;
  s.box_length = f.box_length;
  s.offset = offsetInBox(f.offset, f.box_length);  // [0, L) whichever way the trajectory records it
  s.shear_rate = f.shear_rate;
  s.step = f.step;
  s.time = f.time;
  s.strain = f.strain;
  s.position = f.position;
  s.velocity = f.velocity;
  s.radius = f.radius;
  return s;
}

InterchangeState stateFromSystem(const System& sys) {
  const Particles& p = sys.particles();
  const LeesEdwardsBox& box = sys.box();
  const std::size_t n = p.size();
  InterchangeState s;
  s.box_length = box.length();
  s.offset = box.offset();
  s.shear_rate = box.shearRate();
  s.step = sys.stepCount();
  s.time = sys.time();
  s.strain = box.strain();
  s.position.resize(3 * n);
  s.velocity.resize(3 * n);
  s.radius.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto r = static_cast<std::size_t>(p.id[k]);
    s.position[3 * r] = p.x[k];
    s.position[3 * r + 1] = p.y[k];
    s.position[3 * r + 2] = p.z[k];
    s.velocity[3 * r] = sys.fluctuationVx(k);
    s.velocity[3 * r + 1] = p.vy[k];
    s.velocity[3 * r + 2] = p.vz[k];
    s.radius[r] = p.radius[k];
  }
  return s;
}

ExportFormat exportFormatNamed(const std::string& name) {
  if (name == "gsd") return ExportFormat::Gsd;
  if (name == "lammps-data") return ExportFormat::LammpsData;
  if (name == "lammps-dump") return ExportFormat::LammpsDump;
  if (name == "xyz") return ExportFormat::Xyz;
  throw InputError(fmt::format("export: unknown --format '{}' (formats: gsd, lammps-data, lammps-dump, xyz)", name));
}

const char* exportExtension(ExportFormat f) {
  switch (f) {
    case ExportFormat::Gsd: return ".gsd";
    case ExportFormat::LammpsData: return ".data";
    case ExportFormat::LammpsDump: return ".dump";
    case ExportFormat::Xyz: return ".xyz";
  }
  return "";
}

std::string exportBytes(const InterchangeState& s, ExportFormat f, const std::string& title) {
  switch (f) {
    case ExportFormat::Gsd: return gsdFile(s);
    case ExportFormat::LammpsData: return lammpsData(s, title);
    case ExportFormat::LammpsDump: return lammpsDump(s);
    case ExportFormat::Xyz: return extendedXyz(s, title);
  }
  return "";
}

void writeNewFile(const std::string& path, const std::string& contents, bool force) {
  std::error_code ec;
  const fs::path target(path);
  if (fs::is_directory(target, ec)) throw InputError(fmt::format("output '{}' is a directory", path));
  if (fs::exists(target, ec) && !force)
    throw InputError(fmt::format("output '{}' exists: use --force to replace it", path));
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::is_directory(parent, ec))
    throw InputError(fmt::format("cannot write '{}': no directory '{}'", path, parent.string()));
  const std::string tmp = fmt::format("{}.tmp{}", path, ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(fmt::format("cannot create '{}': {}", tmp, std::strerror(errno)));
  auto failWith = [&](int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
  };
  const char* data = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, data, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      failWith(errno);
    }
    data += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) failWith(errno);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(e)));
  }
  if (!force) {
    // link() never replaces an existing file: a file that appeared meanwhile is not overwritten either.
    if (::link(tmp.c_str(), path.c_str()) == 0) {
      ::unlink(tmp.c_str());
      if (const int dfd = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY); dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
      }
      return;
    }
    const int e = errno;
    if (e == EEXIST || (e != EPERM && e != EOPNOTSUPP && e != EXDEV && e != ENOSYS)) {
      ::unlink(tmp.c_str());
      if (e == EEXIST) throw InputError(fmt::format("output '{}' exists: use --force to replace it", path));
      throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(e)));
    }
    // a file system without hard links: the rename below (the path was free a moment ago)
  }
  replaceFile(tmp, path);
}

int exportCommand(const ExportOptions& o) {
  if (o.source.empty()) throw InputError("export: missing run directory or trajectory file");
  const ExportFormat f = exportFormatNamed(o.format);
  std::error_code ec;
  const fs::path src(o.source);
  if (!fs::exists(src, ec)) throw InputError(fmt::format("export: '{}' does not exist", o.source));
  const fs::path traj = fs::is_directory(src, ec) ? src / "trajectory.h5" : src;
  if (!fs::exists(traj, ec))
    throw InputError(fmt::format("export: no trajectory.h5 in '{}' (a run with output.snapshot_every = 0 writes none)",
                                 o.source));
  const std::uint64_t frames = trajectoryFrameCount(traj.string());
  if (frames == 0) throw InputError(fmt::format("export: trajectory '{}' has no frames", traj.string()));
  if (o.frame < -1 || (o.frame >= 0 && static_cast<std::uint64_t>(o.frame) >= frames))
    throw InputError(fmt::format("export: --frame {} is out of range: '{}' has {} frame{} (0..{}; default the last)",
                                 o.frame, traj.string(), frames, frames == 1 ? "" : "s", frames - 1));
  const std::uint64_t k = o.frame < 0 ? frames - 1 : static_cast<std::uint64_t>(o.frame);
  const std::string out =
      o.output.empty() ? (traj.parent_path() / fmt::format("frame_{}{}", k, exportExtension(f))).string() : o.output;
  // Refused before the frame is read (the write checks again).
  if (!o.force && fs::exists(out, ec)) throw InputError(fmt::format("output '{}' exists: use --force to replace it", out));
  const InterchangeState s = stateFromFrame(readTrajectoryFrame(traj.string(), k));
  writeNewFile(out, exportBytes(s, f, fmt::format("{} frame {}", traj.string(), k)), o.force);
  if (!o.quiet)
    std::fprintf(stderr, "jamflow: wrote %s (%s, frame %llu of %llu: N = %zu, step %lld, strain %.6g)\n", out.c_str(),
                 o.format.c_str(), static_cast<unsigned long long>(k), static_cast<unsigned long long>(frames), s.size(),
                 static_cast<long long>(s.step), s.strain);
  return 0;
}

bool isInterchangeFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

InterchangeState readInterchangeFile(const std::string& path, std::int64_t frame, double fallback_rate) {
  if (!isInterchangeFile(path)) fail(path, "not a file");
  char magic[8] = {};
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot read the file");
    in.read(magic, sizeof magic);
  }
  const unsigned char gsd_magic[8] = {0xDF, 0x65, 0xDF, 0x65, 0xDF, 0x65, 0xDF, 0x65};
  if (std::memcmp(magic, gsd_magic, sizeof magic) == 0) return readGsd(path, frame, fallback_rate);
  return readLammpsData(path, frame, fallback_rate);
}

std::vector<std::string> statedSystemKeys(const std::string& config_path, const std::vector<std::string>& overrides) {
  const char* const keys[] = {"system.n", "system.phi", "system.dispersity"};
  std::vector<std::string> out;
  auto add = [&](const std::string& k) {
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  };
  for (const std::string& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    for (const char* k : keys)
      if (key == k) add(k);
  }
  if (!config_path.empty()) {
    try {
      const toml::table root = toml::parse_file(config_path);
      for (const char* k : keys) {
        const std::string leaf = std::string(k).substr(7);
        if (root["system"][leaf].node() != nullptr) add(k);
      }
    } catch (const toml::parse_error&) {
      // loadConfigFile reports a malformed file before this is asked
    }
  }
  return out;
}

Config configForImport(const Config& given, InterchangeState& s, const std::vector<std::string>& stated,
                       const std::string& source) {
  auto isStated = [&](const char* k) { return std::find(stated.begin(), stated.end(), k) != stated.end(); };
  Config c = given;
  c.n = static_cast<std::int64_t>(s.size());
  if (isStated("system.n") && given.n != c.n)
    fail(source, fmt::format("system.n = {} conflicts with the file's {} particles (the file defines N; drop the key)",
                             given.n, c.n));
  bool large = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = 2.0 * s.radius[i];
    if (std::abs(d - 1.0) <= 1e-6) {
      s.radius[i] = 0.5;
    } else if (std::abs(d - 1.4) <= 1e-6 * 1.4) {
      s.radius[i] = 0.7;
      large = true;
    } else {
      fail(source, fmt::format("particle {} has diameter {:.10g}: jamflow's particles have d = 1 (dispersity mono) or "
                               "d = 1 and 1.4 (bi), in units of the small diameter",
                               i + 1, d));
    }
  }
  c.dispersity = large ? "bi" : "mono";
  if (isStated("system.dispersity") && given.dispersity != c.dispersity)
    fail(source, fmt::format("system.dispersity = \"{}\" conflicts with the file's diameters (\"{}\")", given.dispersity,
                             c.dispersity));
  // system.phi: the value whose box length (Config::boxLength) is the file's L bit for bit, so that config.toml,
  // a --resume and the checkpoint all see the same box. cbrt is not monotone in the last bit, so the doubles
  // around the estimate are all tried. Not every double L is a length the formula gives; then the nearest one
  // (an ulp off) is the box, and loadInterchangeState wraps the positions into it.
  const double L = s.box_length;
  c.phi = 1.0;
  const double l1 = c.boxLength();
  const double phi0 = (l1 / L) * (l1 / L) * (l1 / L);
  double best_phi = phi0, best_miss = INFINITY;
  // The shortest decimal that gives L first (a jamflow state's own phi, e.g. 0.639, rather than a neighbour).
  for (int digits = 1; digits <= 17 && best_miss > 0.0; ++digits) {
    c.phi = std::strtod(fmt::format("{:.{}g}", phi0, digits).c_str(), nullptr);
    if (c.phi > 0.0 && c.boxLength() == L) {
      best_miss = 0.0;
      best_phi = c.phi;
    }
  }
  double up = phi0, down = phi0;
  for (int k = 0; k < 256 && best_miss > 0.0; ++k) {
    for (const double phi : {up, down}) {
      c.phi = phi;
      const double miss = std::abs(c.boxLength() - L);
      if (miss < best_miss) {
        best_miss = miss;
        best_phi = phi;
      }
    }
    up = std::nextafter(up, 2.0);
    down = std::nextafter(down, 0.0);
  }
  c.phi = best_phi;
  if (!(c.phi > 0.0 && c.phi < 1.0))
    fail(source, fmt::format("N = {} spheres in a box of length {:.10g} give volume fraction {:.6g}: impossible", c.n, L,
                             c.phi));
  if (isStated("system.phi") && std::abs(given.phi - c.phi) > 1e-6 * c.phi)
    fail(source, fmt::format("system.phi = {:.10g} conflicts with the file's volume fraction {:.10g} (its N, diameters "
                             "and box length {:.10g})",
                             given.phi, c.phi, L));
  c.validate();
  return c;
}

void loadInterchangeState(System& sys, const InterchangeState& s) {
  Particles& p = sys.particles();
  if (p.size() != s.size())
    throw std::logic_error("loadInterchangeState: the System was not built for this state (particle count)");
  LeesEdwardsBox& box = sys.box();
  box.setStrain(strainForOffset(box.length(), s.offset));
  const bool peculiar = sys.peculiarVelocities();
  for (std::size_t i = 0; i < s.size(); ++i) {
    p.x[i] = s.position[3 * i];
    p.y[i] = s.position[3 * i + 1];
    p.z[i] = s.position[3 * i + 2];
    p.ix[i] = p.iy[i] = p.iz[i] = 0;
    // Were the box length of the config an ulp off the file's, the positions are brought into it.
    box.wrapPeculiar(p.x[i], p.y[i], p.z[i], p.ix[i], p.iy[i], p.iz[i]);
    p.ix[i] = p.iy[i] = p.iz[i] = 0;
    p.radius[i] = s.radius[i];
    p.vx[i] = s.velocity[3 * i] + (peculiar ? 0.0 : box.streamingVelocityX(p.y[i]));
    p.vy[i] = s.velocity[3 * i + 1];
    p.vz[i] = s.velocity[3 * i + 2];
    p.id[i] = static_cast<std::int64_t>(i);
  }
  for (auto* a : {&p.fx, &p.fy, &p.fz, &p.dx_na, &p.dy_na, &p.dz_na, &p.dx_nl, &p.dy_nl, &p.dz_nl})
    std::fill(a->begin(), a->end(), 0.0);
  sys.setStepCount(0);
}

}  // namespace jamflow
