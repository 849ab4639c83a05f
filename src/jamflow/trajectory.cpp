// H5MD trajectory writer/reader over the HDF5 C API (layout in trajectory.hpp).
#include "jamflow/trajectory.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numeric>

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

void createElement(hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& tail) {
  const hid_t g = group(loc, name);
  createSeries(g, "step", H5T_NATIVE_INT64, {});
  createSeries(g, "time", H5T_NATIVE_DOUBLE, {});
  createSeries(g, "value", type, tail);
  H5Gclose(g);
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

const char* const kElements[] = {"/particles/all/box/edges",     "/particles/all/position",
                                 "/particles/all/velocity",      "/particles/all/image",
                                 "/particles/all/nonaffine_displacement", "/observables/lees_edwards/offset",
                                 "/observables/lees_edwards/strain", "/observables/lees_edwards/shear_rate"};

}  // namespace

TrajectoryWriter::~TrajectoryWriter() {
  try {
    close();
  } catch (...) {
  }
}

void TrajectoryWriter::open(const std::string& path, const System& sys, bool resume, std::uint64_t frames) {
  n_ = sys.particles().size();
  path_ = path;
  if (resume && std::filesystem::exists(path)) {
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    try {
      if (file_ < 0) throw InputError("unreadable");
      for (const char* e : kElements)
        for (const char* part : {"/step", "/time", "/value"}) truncateSeries(file_, std::string(e) + part, frames);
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
  const hid_t h5md = group(file_, "h5md");
  attrInts(h5md, "version", {1, 1});
  const hid_t author = group(h5md, "author");
  attrString(author, "name", "jamflow user");
  H5Gclose(author);
  const hid_t creator = group(h5md, "creator");
  attrString(creator, "name", "jamflow");
  attrString(creator, "version", "0.1.0");
  H5Gclose(creator);
  const hid_t modules = group(h5md, "modules");
  const hid_t le = group(modules, "lees_edwards");
  attrInts(le, "version", {1, 0});
  attrString(le, "description",
             "Sliding-brick Lees-Edwards: flow x, gradient y; offset = strain*L mod L; an image one box up in y is "
             "shifted by +offset in x and +shear_rate*L in vx");
  H5Gclose(le);
  H5Gclose(modules);
  H5Gclose(h5md);
  const hid_t particles = group(file_, "particles");
  const hid_t all = group(particles, "all");
  const hid_t boxg = group(all, "box");
  attrInts(boxg, "dimension", {3});
  {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 9);
    const hsize_t dims[1] = {3};
    const hid_t space = H5Screate_simple(1, dims, nullptr);
    const hid_t a = H5Acreate2(boxg, "boundary", type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char b[3][9] = {"periodic", "periodic", "periodic"};
    H5Awrite(a, type, b);
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
  }
  createElement(boxg, "edges", H5T_NATIVE_DOUBLE, {3});
  H5Gclose(boxg);
  const hsize_t n = n_;
  createElement(all, "position", H5T_NATIVE_DOUBLE, {n, 3});
  createElement(all, "velocity", H5T_NATIVE_DOUBLE, {n, 3});
  createElement(all, "image", H5T_NATIVE_INT32, {n, 3});
  createElement(all, "nonaffine_displacement", H5T_NATIVE_DOUBLE, {n, 3});
  {
    std::vector<double> radius(n_);
    const Particles& p = sys.particles();
    for (std::size_t k = 0; k < n_; ++k) radius[static_cast<std::size_t>(p.id[k])] = p.radius[k];
    const hsize_t dims[1] = {n};
    const hid_t space = H5Screate_simple(1, dims, nullptr);
    const hid_t d = H5Dcreate2(all, "radius", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, radius.data()), "write radii");
    H5Dclose(d);
    H5Sclose(space);
  }
  H5Gclose(all);
  H5Gclose(particles);
  const hid_t obs = group(file_, "observables");
  const hid_t leo = group(obs, "lees_edwards");
  createElement(leo, "offset", H5T_NATIVE_DOUBLE, {});
  createElement(leo, "strain", H5T_NATIVE_DOUBLE, {});
  createElement(leo, "shear_rate", H5T_NATIVE_DOUBLE, {});
  H5Gclose(leo);
  H5Gclose(obs);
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
  auto stamp = [&](const std::string& base) {
    appendRow(file_, base + "/step", H5T_NATIVE_INT64, &step, row);
    appendRow(file_, base + "/time", H5T_NATIVE_DOUBLE, &time, row);
  };
  buf_.resize(3 * n_);
  ibuf_.resize(3 * n_);
  auto put = [&](const std::string& base, const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<double>& c, bool fluct) {
    for (std::size_t k = 0; k < n_; ++k) {
      const auto r = static_cast<std::size_t>(p.id[k]);
      buf_[3 * r] = fluct ? sys.fluctuationVx(k) : a[k];
      buf_[3 * r + 1] = b[k];
      buf_[3 * r + 2] = c[k];
    }
    stamp(base);
    appendRow(file_, base + "/value", H5T_NATIVE_DOUBLE, buf_.data(), row);
  };
  put("/particles/all/position", p.x, p.y, p.z, false);
  put("/particles/all/velocity", p.vx, p.vy, p.vz, true);
  put("/particles/all/nonaffine_displacement", p.dx_na, p.dy_na, p.dz_na, false);
  for (std::size_t k = 0; k < n_; ++k) {
    const auto r = static_cast<std::size_t>(p.id[k]);
    ibuf_[3 * r] = p.ix[k];
    ibuf_[3 * r + 1] = p.iy[k];
    ibuf_[3 * r + 2] = p.iz[k];
  }
  stamp("/particles/all/image");
  appendRow(file_, "/particles/all/image/value", H5T_NATIVE_INT32, ibuf_.data(), row);
  const double edges[3] = {box.length(), box.length(), box.length()};
  stamp("/particles/all/box/edges");
  appendRow(file_, "/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, edges, row);
  const double offset = box.offset(), rate = box.shearRate();
  for (auto [name, value] : {std::pair{"offset", offset}, std::pair{"strain", run_strain}, std::pair{"shear_rate", rate}}) {
    const std::string base = std::string("/observables/lees_edwards/") + name;
    stamp(base);
    appendRow(file_, base + "/value", H5T_NATIVE_DOUBLE, &value, row);
  }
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
  readRow(f.id, "/observables/lees_edwards/offset/value", H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.offset = scalar.at(0);
  readRow(f.id, "/observables/lees_edwards/strain/value", H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.strain = scalar.at(0);
  readRow(f.id, "/observables/lees_edwards/shear_rate/value", H5T_NATIVE_DOUBLE, frame, scalar, path);
  out.shear_rate = scalar.at(0);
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
