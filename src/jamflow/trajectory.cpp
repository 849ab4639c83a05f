// H5MD trajectory writer/reader over the HDF5 C API (layout in trajectory.hpp).
#include "jamflow/trajectory.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <type_traits>
#include <variant>

#include "jamflow/build_info.hpp"
#include "jamflow/errors.hpp"

namespace jamflow {

namespace {

struct Silence {  // HDF5 prints its own error stack unless told not to
  Silence() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const Silence kSilence;

void check(herr_t status, const char* what) {
  if (status < 0) throw InputError(fmt::format("trajectory: HDF5 failed to {}", what));
}
hid_t checkId(hid_t id, const char* what) {
  if (id < 0) throw InputError(fmt::format("trajectory: HDF5 failed to {}", what));
  return id;
}

void attrString(hid_t loc, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, type, value.c_str()), "write an attribute");
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

void attrInts(hid_t loc, const char* name, const std::vector<int>& v) {
  const hsize_t dims[1] = {v.size()};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t a = H5Acreate2(loc, name, H5T_NATIVE_INT, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, H5T_NATIVE_INT, v.data()), "write an attribute");
  H5Aclose(a);
  H5Sclose(space);
}

hid_t group(hid_t loc, const char* name) { return checkId(H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), name); }

// Extendible dataset with first dimension unlimited; `tail` gives the other dimensions.
void createSeries(hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& tail) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{1};
  for (hsize_t t : tail) {
    dims.push_back(t);
    maxdims.push_back(t);
    chunk.push_back(t);
  }
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
  const hid_t d = checkId(H5Dcreate2(loc, name, type, space, H5P_DEFAULT, plist, H5P_DEFAULT), name);
  H5Dclose(d);
  H5Pclose(plist);
  H5Sclose(space);
}

// Closes an HDF5 handle when it leaves scope, so that an error path leaves no object open.
struct Closer {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Closer() {
    if (id >= 0) close(id);
  }
};

// Append one row to an extendible dataset.
void appendRow(hid_t file, const std::string& path, hid_t type, const void* data, hsize_t row) {
  const Closer d{checkId(H5Dopen2(file, path.c_str(), H5P_DEFAULT), "open a dataset"), H5Dclose};
  std::vector<hsize_t> dims;
  {
    const Closer space{checkId(H5Dget_space(d.id), "read a dataspace"), H5Sclose};
    const int rank = H5Sget_simple_extent_ndims(space.id);
    dims.resize(static_cast<std::size_t>(std::max(rank, 0)));
    H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  }
  dims[0] = row + 1;
  check(H5Dset_extent(d.id, dims.data()), "extend a dataset (disk full?)");
  const Closer space{checkId(H5Dget_space(d.id), "read a dataspace"), H5Sclose};
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = row;
  count[0] = 1;
  check(H5Sselect_hyperslab(space.id, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), "select a frame");
  const Closer mem{checkId(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), "make a dataspace"),
                   H5Sclose};
  check(H5Dwrite(d.id, type, mem.id, space.id, H5P_DEFAULT, data), "write a frame (disk full?)");
}

void truncateSeries(hid_t file, const std::string& path, hsize_t rows) {
  const Closer d{checkId(H5Dopen2(file, path.c_str(), H5P_DEFAULT), "open a dataset"), H5Dclose};
  std::vector<hsize_t> dims;
  {
    const Closer space{checkId(H5Dget_space(d.id), "read a dataspace"), H5Sclose};
    const int rank = H5Sget_simple_extent_ndims(space.id);
    dims.resize(static_cast<std::size_t>(std::max(rank, 0)));
    H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  }
  if (dims.empty() || dims[0] < rows)
    throw InputError(fmt::format("trajectory: dataset {} has fewer frames than the checkpoint expects ({})", path, rows));
  dims[0] = rows;
  check(H5Dset_extent(d.id, dims.data()), "truncate a dataset");
}

// Every element shares the step and time datasets of /particles/all/position (hard links): the frames are
// sampled together, and H5MD requires it of box and image.
constexpr const char* kStep = "/particles/all/position/step";
constexpr const char* kTime = "/particles/all/position/time";
// The value datasets a frame appends to (a resume cuts each back to the checkpoint's frame count).
const char* const kValues[] = {"/particles/all/position/value",
                               "/particles/all/velocity/value",
                               "/particles/all/box/edges/value",
                               "/particles/all/box_crossings/value",
                               "/particles/all/nonaffine_displacement/value",
                               "/particles/all/lees_edwards/offset/value",
                               "/particles/all/lees_edwards/direction/value",
                               "/particles/all/lees_edwards/normal/value",
                               "/observables/lees_edwards_offset/value",
                               "/observables/strain/value",
                               "/observables/shear_rate/value"};

// Units (H5MD units module): the reduced system of the model, d = M = k = 1.
constexpr const char* kUnitSystem = "reduced";
constexpr const char* kUnitSystemMeaning =
    "d: particle diameter (the small one when bidisperse); M: particle mass; t0 = sqrt(M/k), k the contact "
    "stiffness. The model's values are d = M = k = 1.";
constexpr const char* kLength = "d";
constexpr const char* kRate = "t0-1";

// The H5MD units module's attribute: scalar, variable-length ASCII string.
void attrVlString(hid_t loc, const char* name, const std::string& value) {
  const Closer type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, H5T_VARIABLE);
  H5Tset_cset(type.id, H5T_CSET_ASCII);
  const Closer space{H5Screate(H5S_SCALAR), H5Sclose};
  const Closer a{checkId(H5Acreate2(loc, name, type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose};
  const char* text = value.c_str();
  check(H5Awrite(a.id, type.id, &text), "write an attribute");
}

template <class T>
void attrScalar(hid_t loc, const char* name, hid_t type, T value) {
  const Closer space{H5Screate(H5S_SCALAR), H5Sclose};
  const Closer a{checkId(H5Acreate2(loc, name, type, space.id, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose};
  check(H5Awrite(a.id, type, &value), "write an attribute");
}

// A time-dependent element whose step and time are those of the position element.
void createLinkedElement(hid_t file, hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& tail,
                         const char* unit) {
  const Closer g{group(loc, name), H5Gclose};
  check(H5Lcreate_hard(file, kStep, g.id, "step", H5P_DEFAULT, H5P_DEFAULT), "link a step dataset");
  check(H5Lcreate_hard(file, kTime, g.id, "time", H5P_DEFAULT, H5P_DEFAULT), "link a time dataset");
  createSeries(g.id, "value", type, tail);
  if (unit) {
    const Closer d{checkId(H5Dopen2(g.id, "value", H5P_DEFAULT), "open a dataset"), H5Dclose};
    attrVlString(d.id, "unit", unit);
  }
}

void attrDescription(hid_t file, const std::string& path, const char* text) {
  const Closer o{checkId(H5Oopen(file, path.c_str(), H5P_DEFAULT), "open an object"), H5Oclose};
  attrString(o.id, "description", text);
}

// HDF5 has no boolean type; h5py's convention is an 8-bit enum FALSE = 0, TRUE = 1 (read back as numpy bool).
hid_t booleanType() {
  const hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
  std::int8_t v = 0;
  H5Tenum_insert(t, "FALSE", &v);
  v = 1;
  H5Tenum_insert(t, "TRUE", &v);
  return t;
}

// /parameters: the resolved configuration, as config.toml's text and as one typed attribute per key in a group
// per section (the unit and meaning of each key are in the TOML comments of `jamflow run --help`).
void writeParameters(hid_t file, const Config& cfg) {
  const Closer params{group(file, "parameters"), H5Gclose};
  attrString(params.id, "config_toml", cfg.toToml());
  const Closer boolean{booleanType(), H5Tclose};
  std::string section;
  hid_t sec = -1;
  for (const auto& e : cfg.entries()) {
    const std::string s = e.key.substr(0, e.key.find('.')), leaf = e.key.substr(s.size() + 1);
    if (s != section) {
      if (sec >= 0) H5Gclose(sec);
      sec = group(params.id, s.c_str());
      section = s;
    }
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, std::string>) attrString(sec, leaf.c_str(), v);
          else if constexpr (std::is_same_v<T, bool>) attrScalar(sec, leaf.c_str(), boolean.id, static_cast<std::int8_t>(v));
          else if constexpr (std::is_same_v<T, double>) attrScalar(sec, leaf.c_str(), H5T_NATIVE_DOUBLE, v);
          else attrScalar(sec, leaf.c_str(), H5T_NATIVE_INT64, v);
        },
        e.value);
  }
  if (sec >= 0) H5Gclose(sec);
}

}  // namespace

TrajectoryWriter::~TrajectoryWriter() {
  try {
    close();
  } catch (...) {
  }
}

void TrajectoryWriter::open(const std::string& path, const System& sys, const Config& cfg, bool resume,
                            std::uint64_t frames) {
  n_ = sys.particles().size();
  path_ = path;
  if (resume && std::filesystem::exists(path)) {
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (file_ >= 0 && H5Lexists(file_, "/particles/all", H5P_DEFAULT) > 0 &&
        H5Lexists(file_, "/particles/all/box_crossings", H5P_DEFAULT) <= 0) {
      H5Fclose(file_);
      file_ = -1;
      throw InputError(fmt::format("--resume: trajectory '{}' has the layout of an older jamflow (before H5MD 1.1 "
                                   "conformance); move it away to continue the run with a new trajectory file",
                                   path));
    }
    try {
      if (file_ < 0) throw InputError("unreadable");
      truncateSeries(file_, kStep, frames);
      truncateSeries(file_, kTime, frames);
      for (const char* v : kValues) truncateSeries(file_, v, frames);
      frames_ = frames;
      return;
    } catch (const InputError&) {
      if (file_ >= 0) H5Fclose(file_);
      file_ = -1;
      throw InputError(fmt::format("--resume: trajectory '{}' is corrupt or does not match the checkpoint; move it "
                                   "away to continue the run with a new trajectory file",
                                   path));
    }
  }
  if (resume)
    std::fprintf(stderr, "jamflow: warning: no trajectory '%s' to continue: new frames go to a new file\n", path.c_str());
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw InputError(fmt::format("cannot create trajectory '{}'", path));
  {
    const Closer h5md{group(file_, "h5md"), H5Gclose};
    attrInts(h5md.id, "version", {1, 1});
    const Closer author{group(h5md.id, "author"), H5Gclose};
    const char* user = std::getenv("USER");
    attrString(author.id, "name", user && *user ? user : "unknown");
    const Closer creator{group(h5md.id, "creator"), H5Gclose};
    attrString(creator.id, "name", "jamflow");
    attrString(creator.id, "version", projectVersion());
    const Closer modules{group(h5md.id, "modules"), H5Gclose};
    const Closer units{group(modules.id, "units"), H5Gclose};
    attrInts(units.id, "version", {1, 0});
    attrVlString(units.id, "system", kUnitSystem);
    attrString(units.id, "description", kUnitSystemMeaning);
    const Closer le{group(modules.id, "lees_edwards"), H5Gclose};
    attrInts(le.id, "version", {1, 0});
    attrString(le.id, "description",
               "Sliding-brick Lees-Edwards: flow x, gradient y; offset = strain*L mod L; an image one box up in y is "
               "shifted by +offset in x and +shear_rate*L in vx. The same state is particles/all/box/edges (the "
               "sheared cell) and particles/all/lees_edwards (ESPResSo's layout).");
  }
  const hsize_t n = n_;
  {
    const Closer particles{group(file_, "particles"), H5Gclose};
    const Closer all{group(particles.id, "all"), H5Gclose};
    {
      const Closer position{group(all.id, "position"), H5Gclose};
      createSeries(position.id, "step", H5T_NATIVE_INT64, {});
      createSeries(position.id, "time", H5T_NATIVE_DOUBLE, {});
      createSeries(position.id, "value", H5T_NATIVE_DOUBLE, {n, 3});
    }
    // No `unit` on position, velocity and their time: MDAnalysis 2.4 (Debian 12) rejects any unit string
    // outside its table (nm, ps, ...) even with convert_units=False, and reduced units are not in it. Their
    // unit is said in their description (and by /h5md/modules/units).
    attrDescription(file_, kTime, "simulation time, in units of t0 = sqrt(M/k)");
    attrDescription(file_, "/particles/all/position/value",
                    "in units of d; wrapped into the cube [0, L)^3, an equivalent periodic image in the sheared cell "
                    "of box/edges; rows in particle-id order");
    {
      const Closer boxg{group(all.id, "box"), H5Gclose};
      attrScalar(boxg.id, "dimension", H5T_NATIVE_INT, 3);
      const Closer type{H5Tcopy(H5T_C_S1), H5Tclose};
      H5Tset_size(type.id, 9);
      const hsize_t dims[1] = {3};
      const Closer space{H5Screate_simple(1, dims, nullptr), H5Sclose};
      const Closer a{checkId(H5Acreate2(boxg.id, "boundary", type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), "boundary"),
                     H5Aclose};
      const char b[3][9] = {"periodic", "periodic", "periodic"};
      check(H5Awrite(a.id, type.id, b), "write an attribute");
      createLinkedElement(file_, boxg.id, "edges", H5T_NATIVE_DOUBLE, {3, 3}, kLength);
    }
    attrDescription(file_, "/particles/all/box/edges/value",
                    "rows: the edge vectors (L, 0, 0), (offset, L, 0), (0, 0, L) with the Lees-Edwards offset "
                    "folded into (-L/2, L/2]: the images of the sheared cell are those of the sliding brick");
    createLinkedElement(file_, all.id, "velocity", H5T_NATIVE_DOUBLE, {n, 3}, nullptr);
    attrDescription(file_, "/particles/all/velocity/value",
                    "in units of d/t0; fluctuation velocity v = dr/dt - shear_rate*(y - L/2) e_x (the lab-frame velocity less the mean "
                    "shear flow, which is zero at mid-height)");
    createLinkedElement(file_, all.id, "box_crossings", H5T_NATIVE_INT32, {n, 3}, nullptr);
    attrDescription(file_, "/particles/all/box_crossings/value",
                    "net crossings of the x, y, z faces; not H5MD's image: a y crossing also shifts x by the offset "
                    "of that moment (use nonaffine_displacement for displacements)");
    createLinkedElement(file_, all.id, "nonaffine_displacement", H5T_NATIVE_DOUBLE, {n, 3}, kLength);
    attrDescription(file_, "/particles/all/nonaffine_displacement/value",
                    "integral of the fluctuation velocity since the start of the run");
    {
      const Closer le{group(all.id, "lees_edwards"), H5Gclose};
      createLinkedElement(file_, le.id, "offset", H5T_NATIVE_DOUBLE, {1}, kLength);
      createLinkedElement(file_, le.id, "direction", H5T_NATIVE_INT32, {1}, nullptr);
      createLinkedElement(file_, le.id, "normal", H5T_NATIVE_INT32, {1}, nullptr);
    }
    attrDescription(file_, "/particles/all/lees_edwards/direction/value", "shear (flow) direction: axis 0 = x");
    attrDescription(file_, "/particles/all/lees_edwards/normal/value", "shear plane normal (gradient): axis 1 = y");
    std::vector<double> radius(n_);
    const Particles& p = sys.particles();
    for (std::size_t k = 0; k < n_; ++k) radius[static_cast<std::size_t>(p.id[k])] = p.radius[k];
    const hsize_t dims[1] = {n};
    const Closer space{H5Screate_simple(1, dims, nullptr), H5Sclose};
    const Closer d{checkId(H5Dcreate2(all.id, "radius", H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT,
                                      H5P_DEFAULT), "create radii"),
                   H5Dclose};
    check(H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, radius.data()), "write radii");
    attrVlString(d.id, "unit", kLength);
  }
  {
    const Closer obs{group(file_, "observables"), H5Gclose};
    createLinkedElement(file_, obs.id, "lees_edwards_offset", H5T_NATIVE_DOUBLE, {}, kLength);
    createLinkedElement(file_, obs.id, "strain", H5T_NATIVE_DOUBLE, {}, nullptr);
    attrDescription(file_, "/observables/strain/value", "shear strain since the start of this run");
    createLinkedElement(file_, obs.id, "shear_rate", H5T_NATIVE_DOUBLE, {}, kRate);
  }
  writeParameters(file_, cfg);
  frames_ = 0;
  H5Fflush(file_, H5F_SCOPE_GLOBAL);
}

void TrajectoryWriter::writeFrame(const System& sys, double run_strain) {
  try {
    writeFrameUnchecked(sys, run_strain);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", path_, e.what()));
  }
}

void TrajectoryWriter::writeFrameUnchecked(const System& sys, double run_strain) {
  const Particles& p = sys.particles();
  const LeesEdwardsBox& box = sys.box();
  const std::int64_t step = sys.stepCount();
  const double time = sys.time();
  const hsize_t row = frames_;
  appendRow(file_, kStep, H5T_NATIVE_INT64, &step, row);
  appendRow(file_, kTime, H5T_NATIVE_DOUBLE, &time, row);
  buf_.resize(3 * n_);
  ibuf_.resize(3 * n_);
  auto put = [&](const char* value, const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<double>& c, bool fluct) {
    for (std::size_t k = 0; k < n_; ++k) {
      const auto r = static_cast<std::size_t>(p.id[k]);
      buf_[3 * r] = fluct ? sys.fluctuationVx(k) : a[k];
      buf_[3 * r + 1] = b[k];
      buf_[3 * r + 2] = c[k];
    }
    appendRow(file_, value, H5T_NATIVE_DOUBLE, buf_.data(), row);
  };
  put("/particles/all/position/value", p.x, p.y, p.z, false);
  put("/particles/all/velocity/value", p.vx, p.vy, p.vz, true);
  put("/particles/all/nonaffine_displacement/value", p.dx_na, p.dy_na, p.dz_na, false);
  for (std::size_t k = 0; k < n_; ++k) {
    const auto r = static_cast<std::size_t>(p.id[k]);
    ibuf_[3 * r] = p.ix[k];
    ibuf_[3 * r + 1] = p.iy[k];
    ibuf_[3 * r + 2] = p.iz[k];
  }
  appendRow(file_, "/particles/all/box_crossings/value", H5T_NATIVE_INT32, ibuf_.data(), row);
  const double L = box.length();
  const double edges[9] = {L, 0.0, 0.0, box.foldedTilt() * L, L, 0.0, 0.0, 0.0, L};
  appendRow(file_, "/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, edges, row);
  const double offset = box.offset(), rate = box.shearRate();
  const std::int32_t direction = 0, normal = 1;
  appendRow(file_, "/particles/all/lees_edwards/offset/value", H5T_NATIVE_DOUBLE, &offset, row);
  appendRow(file_, "/particles/all/lees_edwards/direction/value", H5T_NATIVE_INT32, &direction, row);
  appendRow(file_, "/particles/all/lees_edwards/normal/value", H5T_NATIVE_INT32, &normal, row);
  appendRow(file_, "/observables/lees_edwards_offset/value", H5T_NATIVE_DOUBLE, &offset, row);
  appendRow(file_, "/observables/strain/value", H5T_NATIVE_DOUBLE, &run_strain, row);
  appendRow(file_, "/observables/shear_rate/value", H5T_NATIVE_DOUBLE, &rate, row);
  ++frames_;
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush the trajectory (disk full?)");
}

void TrajectoryWriter::close() {
  if (file_ >= 0) {
    const herr_t st = H5Fclose(file_);
    file_ = -1;
    if (st < 0) throw InputError("trajectory: HDF5 failed to close the file (disk full?)");
  }
}

namespace {
struct FileHandle {
  hid_t id;
  explicit FileHandle(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {
    if (id < 0) throw InputError(fmt::format("cannot open trajectory '{}' (missing, or not an HDF5 file)", path));
  }
  ~FileHandle() { H5Fclose(id); }
};

std::vector<hsize_t> dimsOf(hid_t file, const std::string& path, const std::string& fname) {
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw InputError(fmt::format("trajectory '{}' is not a jamflow H5MD file: {} missing", fname, path));
  const hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(std::max(rank, 0));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(d);
  return dims;
}

template <class T>
void readRow(hid_t file, const std::string& path, hid_t type, std::uint64_t row, std::vector<T>& out,
             const std::string& fname) {
  const auto dims = dimsOf(file, path, fname);
  if (dims.empty() || row >= dims[0]) throw InputError(fmt::format("trajectory '{}': frame {} missing in {}", fname, row, path));
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = row;
  count[0] = 1;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hsize_t total = std::accumulate(count.begin(), count.end(), hsize_t{1}, std::multiplies<>());
  out.resize(total);
  const hid_t mem = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  const herr_t st = H5Dread(d, type, mem, space, H5P_DEFAULT, out.data());
  H5Sclose(mem);
  H5Sclose(space);
  H5Dclose(d);
  if (st < 0) throw InputError(fmt::format("trajectory '{}' is corrupt: cannot read {}", fname, path));
}
}  // namespace

bool trajectoryWritersMayShareAProcess() {
  hbool_t threadsafe = 0;
  H5is_library_threadsafe(&threadsafe);
  return threadsafe != 0;
}

std::uint64_t trajectoryFrameCount(const std::string& path) {
  FileHandle f(path);
  return dimsOf(f.id, "/particles/all/position/value", path).at(0);
}

TrajectoryFrame readTrajectoryFrame(const std::string& path, std::uint64_t frame) {
  FileHandle f(path);
  TrajectoryFrame out;
  std::vector<double> scalar;
  std::vector<std::int64_t> step;
  readRow(f.id, "/particles/all/position/step", H5T_NATIVE_INT64, frame, step, path);
  out.step = step.at(0);
  readRow(f.id, "/particles/all/position/time", H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.time = scalar.at(0);
  // Files of jamflow before its H5MD 1.1 layout kept the Lees-Edwards record in /observables/lees_edwards/.
  auto first = [&](const char* now, const char* before) {
    return H5Lexists(f.id, "/observables/strain", H5P_DEFAULT) > 0 ? now : before;
  };
  readRow(f.id, first("/observables/lees_edwards_offset/value", "/observables/lees_edwards/offset/value"),
          H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.offset = scalar.at(0);
  readRow(f.id, first("/observables/strain/value", "/observables/lees_edwards/strain/value"), H5T_NATIVE_DOUBLE, frame,
          scalar, path);
  out.strain = scalar.at(0);
  readRow(f.id, first("/observables/shear_rate/value", "/observables/lees_edwards/shear_rate/value"),
          H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.shear_rate = scalar.at(0);
  // The edge matrix (or, in older files, the cube's edge vector): its first element is L either way.
  readRow(f.id, "/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.box_length = scalar.at(0);
  readRow(f.id, "/particles/all/position/value", H5T_NATIVE_DOUBLE, frame, out.position, path);
  readRow(f.id, "/particles/all/velocity/value", H5T_NATIVE_DOUBLE, frame, out.velocity, path);
  const auto rdims = dimsOf(f.id, "/particles/all/radius", path);
  out.radius.resize(rdims.at(0));
  const hid_t d = H5Dopen2(f.id, "/particles/all/radius", H5P_DEFAULT);
  const herr_t st = H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.radius.data());
  H5Dclose(d);
  if (st < 0) throw InputError(fmt::format("trajectory '{}' is corrupt: cannot read radii", path));
  return out;
}

}  // namespace jamflow
