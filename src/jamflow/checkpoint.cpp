// Checkpoint (de)serialisation with size, version and CRC-32 checks.
#include "jamflow/checkpoint.hpp"

#include <fmt/format.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <limits>
#include <functional>
#include <utility>

#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/serial.hpp"

namespace jamflow {

namespace {

constexpr char kMagic[8] = {'J', 'A', 'M', 'F', 'L', 'O', 'W', 'C'};
constexpr std::size_t kHeader = 8 + 4 + 4 + 8 + 4;

// The payload goes through the one binary serialiser (serial.hpp); the reader also carries the format version
// of the file being read.
using Writer = BinaryWriter;
class Reader : public BinaryReader {
 public:
  Reader(const char* d, std::size_t n, const std::string& p)
      : BinaryReader(d, n, fmt::format("checkpoint '{}' is unusable", p)), path(p) {}
  Reader(std::FILE* f, std::size_t n, const std::string& p)
      : BinaryReader(f, n, fmt::format("checkpoint '{}' is unusable", p)), path(p) {}
  std::string path;
  std::uint32_t version = kCheckpointVersion;  // of the file being read
};

struct Header {
  std::uint64_t payload;
  std::uint32_t crc;
  std::uint32_t version;
};

// Validates the header against the file's actual size (bytes after the header).
Header parseHeader(const char* head, std::size_t available, std::uint64_t actual_payload, const std::string& path) {
  auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("checkpoint '{}' is unusable: {}", path, what));
  };
  if (available < kHeader) fail("file is shorter than the header (truncated)");
  if (std::memcmp(head, kMagic, 8) != 0) fail("not a jamflow checkpoint (bad magic)");
  std::uint32_t version, reserved;
  Header h{};
  std::memcpy(&version, head + 8, 4);
  std::memcpy(&reserved, head + 12, 4);
  std::memcpy(&h.payload, head + 16, 8);
  std::memcpy(&h.crc, head + 24, 4);
  if (version > kCheckpointVersion)
    fail(fmt::format("written by a newer jamflow (format version {}, this build reads up to {})", version,
                     kCheckpointVersion));
  if (version < 1) fail(fmt::format("unknown format version {}", version));
  if (reserved != 0) fail("corrupt header (reserved field is not zero)");
  h.version = version;
  if (h.payload != actual_payload)
    fail(fmt::format("size {} does not match the header's {} (truncated or padded)", actual_payload, h.payload));
  return h;
}

// Validates the header and returns a reader over the payload.
Reader openPayload(const std::string& bytes, const std::string& path) {
  const Header h = parseHeader(bytes.data(), bytes.size(), bytes.size() < kHeader ? 0 : bytes.size() - kHeader, path);
  if (crc32(bytes.data() + kHeader, h.payload) != h.crc)
    throw InputError(fmt::format("checkpoint '{}' is unusable: checksum mismatch (the file is corrupt)", path));
  Reader r(bytes.data() + kHeader, h.payload, path);
  r.version = h.version;
  return r;
}

// An open checkpoint file positioned at its payload, header validated (not yet the CRC).
struct OpenFile {
  std::FILE* f = nullptr;
  Header header{};
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  explicit OpenFile(const std::string& path) {
    f = std::fopen(path.c_str(), "rb");
    if (!f) throw InputError(fmt::format("cannot read '{}': {}", path, std::strerror(errno)));
    try {
      struct stat st {};
      if (::fstat(::fileno(f), &st) != 0 || !S_ISREG(st.st_mode))
        throw InputError(fmt::format("cannot read '{}': not a regular file", path));
      const auto total = static_cast<std::uint64_t>(st.st_size);
      char head[kHeader];
      const std::size_t got = std::fread(head, 1, kHeader, f);
      header = parseHeader(head, got, got < kHeader ? 0 : total - kHeader, path);
    } catch (...) {
      std::fclose(f);
      throw;
    }
  }
  ~OpenFile() { std::fclose(f); }
};

}  // namespace

namespace {

void writePayload(Writer& w, System& sys, const RunState& run) {
  w.str(run.config_toml);
  w.pod(static_cast<std::int64_t>(sys.stepCount()));
  w.pod(sys.box().strain());
  Particles& p = sys.particles();
  for (auto* a : p.realArrays()) w.vec(*a);
  for (auto* a : p.intArrays()) w.vec(*a);
  w.vec(p.id);
  const NeighborList& nl = sys.neighborList();
  // The list as fixed-stride rows, streamed in batches (no full copy of it in memory).
  const std::uint32_t stride = nl.ellStride();
  const std::size_t n = nl.size();
  w.pod(stride);
  w.pod(nl.buildStrain());
  w.pod(static_cast<std::uint64_t>(nl.builds()));
  w.pod(static_cast<std::uint64_t>(n));
  w.bytes(reinterpret_cast<const char*>(nl.counts()), n * sizeof(std::uint32_t));
  w.pod(static_cast<std::uint64_t>(n) * stride);
  constexpr std::size_t kBatchRows = 1024;
  std::vector<std::uint32_t> rows(kBatchRows * stride);
  for (std::size_t i0 = 0; i0 < n; i0 += kBatchRows) {
    const std::size_t i1 = std::min(n, i0 + kBatchRows);
    for (std::size_t i = i0; i < i1; ++i) nl.ellRow(i, stride, rows.data() + (i - i0) * stride);
    w.bytes(reinterpret_cast<const char*>(rows.data()), (i1 - i0) * stride * sizeof(std::uint32_t));
  }
  // Format 2: the near prefix, so that a resumed run evaluates the same pairs in the same order.
  const std::size_t near_n = nl.nearValid() ? n : 0;
  w.pod(static_cast<std::uint64_t>(near_n));
  w.bytes(reinterpret_cast<const char*>(nl.nearCounts()), near_n * sizeof(std::uint32_t));
  const NeighborList::NearFilter& filter = nl.nearFilter();
  w.pod(filter.travel);
  w.pod(filter.strain);
  w.pod(static_cast<std::uint64_t>(filter.steps_since_partition));
  w.pod(static_cast<std::uint64_t>(filter.off ? 1 : 0));
  w.pod(run.start_strain);
  w.vec(run.samples);
  w.pod(run.layer_sum);
  w.pod(run.layer_samples);
  w.pod(run.thermo_bytes);
  w.pod(run.frames);
  w.pod(run.wall_seconds);
  if (run.stream_analysis) {  // the layout of w.vec: the count, then the values
    w.pod(static_cast<std::uint64_t>(run.stream_analysis_size));
    std::size_t streamed = 0;
    run.stream_analysis([&](const double* d, std::size_t count) {
      w.bytes(reinterpret_cast<const char*>(d), count * sizeof(double));
      streamed += count;
    });
    if (streamed != run.stream_analysis_size)
      throw std::logic_error("jamflow internal error: the analysis state changed size while it was written");
  } else {
    w.vec(run.analysis);
  }
  w.pod(static_cast<std::uint64_t>(run.thermo_without_order ? 1 : 0));
}

std::string header(std::uint64_t payload, std::uint32_t crc) {
  std::string out(kHeader, '\0');
  std::memcpy(out.data(), kMagic, 8);
  const std::uint32_t version = kCheckpointVersion, reserved = 0;
  std::memcpy(out.data() + 8, &version, 4);
  std::memcpy(out.data() + 12, &reserved, 4);
  std::memcpy(out.data() + 16, &payload, 8);
  std::memcpy(out.data() + 24, &crc, 4);
  return out;
}

}  // namespace

std::string serializeCheckpoint(System& sys, const RunState& run) {
  std::string payload;
  Writer w([&](const char* d, std::size_t n) { payload.append(d, n); });
  writePayload(w, sys, run);
  return header(w.size(), w.crc()) + payload;
}

void writeCheckpointFile(const std::string& path, System& sys, const RunState& run) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw InputError(fmt::format("cannot create '{}': {}", tmp, std::strerror(errno)));
  bool failed = false;
  auto put = [&](const char* d, std::size_t n) {
    if (!failed && std::fwrite(d, 1, n, f) != n) failed = true;
  };
  const std::string placeholder(kHeader, '\0');
  put(placeholder.data(), placeholder.size());
  Writer w(put);
  writePayload(w, sys, run);
  const std::string head = header(w.size(), w.crc());
  if (!failed && (std::fseek(f, 0, SEEK_SET) != 0 || std::fwrite(head.data(), 1, head.size(), f) != head.size()))
    failed = true;
  if (!failed && (std::fflush(f) != 0 || ::fsync(::fileno(f)) != 0)) failed = true;
  const int err = errno;
  if (std::fclose(f) != 0) failed = true;
  if (failed) {
    std::remove(tmp.c_str());
    throw InputError(fmt::format("cannot write checkpoint '{}': {}", tmp, std::strerror(err ? err : EIO)));
  }
  replaceFile(tmp, path);
}

namespace {

void readPayload(Reader& r, System& sys, RunState& run) {
  run.config_toml = r.str();
  sys.setStepCount(r.pod<std::int64_t>());
  sys.box().setStrain(r.pod<double>());
  Particles& p = sys.particles();
  const std::size_t n = p.size();
  for (auto* a : p.realArrays()) r.vec(*a, n);
  for (auto* a : p.intArrays()) r.vec(*a, n);
  r.vec(p.id, n);
  // The list's fixed-stride rows are streamed into the list's own storage (no full copy in memory).
  const auto stride = r.pod<std::uint32_t>();
  const auto build_strain = r.pod<double>();
  const auto builds = r.pod<std::uint64_t>();
  std::vector<std::uint32_t> count;
  r.vec(count, n);
  for (std::uint32_t c : count)
    if (c > stride || c > NeighborList::kMaxNeighbors) r.fail("neighbour count out of range");
  const auto entries = r.pod<std::uint64_t>();
  if (stride == 0 || entries / stride != n || entries % stride != 0)
    r.fail("array length does not match the configuration");
  r.need(entries * sizeof(std::uint32_t));
  sys.neighborList().restore(build_strain, builds, count, stride, [&](std::uint32_t* dst, std::size_t rows) {
    r.array(dst, rows * stride);
    for (std::size_t k = 0; k < rows * stride; ++k)
      if (dst[k] >= n) r.fail("neighbour index out of range");
  });
  if (r.version >= 2) {  // the near prefix (empty: none yet; the next force evaluation partitions)
    std::vector<std::uint32_t> near;
    r.vec(near);
    NeighborList::NearFilter filter;
    filter.travel = r.pod<double>();
    filter.strain = r.pod<double>();
    filter.steps_since_partition = r.pod<std::uint64_t>();
    const auto off = r.pod<std::uint64_t>();
    if (off > 1) r.fail("corrupt neighbour-list flag");
    filter.off = off == 1;
    if (!near.empty()) {
      if (near.size() != n) r.fail("array length does not match the configuration");
      for (std::size_t i = 0; i < n; ++i)
        if (near[i] > count[i]) r.fail("near neighbour count out of range");
      if (!(filter.travel >= 0.0) || !std::isfinite(filter.travel) || !std::isfinite(filter.strain))
        r.fail("neighbour-list travel is not a finite non-negative number");
      sys.neighborList().restoreNear(near, filter);
    }
  }
  sys.neighborList().noteRadii(sys.particles());
  run.start_strain = r.pod<double>();
  r.vec(run.samples);
  if (r.version <= 2) {  // samples without q6 and layering: widen them (NaN), keep thermo.csv's old columns
    const std::size_t old_fields = ThermoSample::kFieldsWithoutOrder;
    if (run.samples.size() % old_fields != 0) r.fail("thermo sample block has a wrong length");
    std::vector<double> wide;
    wide.reserve(run.samples.size() / old_fields * ThermoSample::kFields);
    for (std::size_t i = 0; i < run.samples.size(); i += old_fields) {
      wide.insert(wide.end(), run.samples.begin() + static_cast<std::ptrdiff_t>(i),
                  run.samples.begin() + static_cast<std::ptrdiff_t>(i + old_fields));
      wide.insert(wide.end(), ThermoSample::kFields - old_fields, std::numeric_limits<double>::quiet_NaN());
    }
    run.samples.swap(wide);
    run.thermo_without_order = true;
  }
  if (run.samples.size() % ThermoSample::kFields != 0) r.fail("thermo sample block has a wrong length");
  run.layer_sum = r.pod<std::array<double, kLayers>>();
  run.layer_samples = r.pod<double>();
  run.thermo_bytes = r.pod<std::uint64_t>();
  run.frames = r.pod<std::uint64_t>();
  run.wall_seconds = r.pod<double>();
  r.vec(run.analysis);
  if (r.version >= 3) run.thermo_without_order = r.pod<std::uint64_t>() != 0;
  if (r.pos != r.size) r.fail("trailing bytes after the payload");
}

}  // namespace

std::string checkpointConfig(const std::string& bytes, const std::string& path) {
  Reader r = openPayload(bytes, path);
  return r.str();
}

void deserializeCheckpoint(const std::string& bytes, const std::string& path, System& sys, RunState& run) {
  Reader r = openPayload(bytes, path);
  readPayload(r, sys, run);
}

std::string checkpointFileConfig(const std::string& path) {
  std::string config;
  {
    OpenFile file(path);
    std::vector<char> chunk(std::size_t{1} << 20);
    std::uint32_t crc = 0;
    for (std::uint64_t left = file.header.payload; left > 0;) {
      const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(left, chunk.size()));
      if (std::fread(chunk.data(), 1, want, file.f) != want)
        throw InputError(fmt::format("checkpoint '{}' is unusable: read error", path));
      crc = crc32(chunk.data(), want, crc);
      left -= want;
    }
    if (crc != file.header.crc)
      throw InputError(fmt::format("checkpoint '{}' is unusable: checksum mismatch (the file is corrupt)", path));
  }
  OpenFile file(path);
  Reader r(file.f, file.header.payload, path);
  return r.str();
}

void deserializeCheckpointFile(const std::string& path, System& sys, RunState& run) {
  OpenFile file(path);
  Reader r(file.f, file.header.payload, path);
  r.version = file.header.version;
  readPayload(r, sys, run);
  if (r.crc() != file.header.crc)
    throw InputError(fmt::format("checkpoint '{}' is unusable: checksum mismatch (the file is corrupt or changed "
                                 "while being read)",
                                 path));
}

}  // namespace jamflow
