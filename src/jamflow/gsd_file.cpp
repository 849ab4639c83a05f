// GSD file layer 2.0 (layout in gsd_file.hpp).
#include "jamflow/gsd_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "jamflow/errors.hpp"

namespace jamflow::gsd {

static_assert(std::endian::native == std::endian::little, "the GSD layer writes the host's bytes (little endian)");

namespace {

constexpr std::uint64_t kMagic = 0x65DF65DF65DF65DFull;
constexpr std::size_t kHeaderBytes = 256, kEntryBytes = 32, kNameBlock = 64;
constexpr std::uint32_t version(std::uint32_t major, std::uint32_t minor) { return major << 16 | minor; }

template <class T>
void put(std::string& out, std::size_t at, T v) {
  std::memcpy(out.data() + at, &v, sizeof(T));
}
template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

std::size_t sizeOf(Type t) {
  switch (t) {
    case Type::U8: case Type::I8: return 1;
    case Type::U16: case Type::I16: return 2;
    case Type::U32: case Type::I32: case Type::F32: return 4;
    case Type::U64: case Type::I64: case Type::F64: return 8;
  }
  return 0;
}

Writer::Writer(std::string application, std::string schema, std::uint32_t schema_major, std::uint32_t schema_minor)
    : application_(std::move(application)), schema_(std::move(schema)),
      schema_version_(version(schema_major, schema_minor)) {}

void Writer::add(std::uint64_t frame, const std::string& name, Type type, std::uint64_t rows, std::uint32_t cols,
                 const void* data) {
  if (!entries_.empty() && frame < entries_.back().frame) throw std::logic_error("gsd::Writer: frames out of order");
  if (cols == 0 || name.empty()) throw std::logic_error("gsd::Writer: a chunk needs a name and at least one column");
  auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) {
    names_.push_back(name);
    it = names_.end() - 1;
  }
  const auto id = static_cast<std::uint16_t>(it - names_.begin());
  for (const Entry& e : entries_)
    if (e.frame == frame && e.id == id) throw std::logic_error("gsd::Writer: chunk " + name + " twice in a frame");
  const std::size_t bytes = rows * cols * sizeOf(type);
  // 8-byte aligned data: readers may map the file and view the chunk in place.
  data_.resize((data_.size() + 7) / 8 * 8);
  entries_.push_back({frame, rows, cols, id, type, data_.size()});
  data_.append(static_cast<const char*>(data), bytes);
}

std::string Writer::bytes() const {
  // Layout: header | data | index | namelist. The index is sorted by (frame, id) as version 2 requires, with one
  // spare zero entry (location 0 ends the list); the namelist holds the names NUL-separated in 64-byte blocks.
  std::vector<Entry> index = entries_;
  std::stable_sort(index.begin(), index.end(),
                   [](const Entry& a, const Entry& b) { return a.frame != b.frame ? a.frame < b.frame : a.id < b.id; });
  std::string names;
  for (const std::string& n : names_) names += n + '\0';
  const std::size_t name_blocks = names.size() / kNameBlock + 1;  // at least one NUL after the last name
  names.resize(name_blocks * kNameBlock, '\0');
  const std::size_t data_at = kHeaderBytes;
  const std::size_t index_at = (data_at + data_.size() + 7) / 8 * 8;
  const std::size_t index_entries = index.size() + 1;
  const std::size_t names_at = index_at + index_entries * kEntryBytes;

  std::string out(names_at + names.size(), '\0');
  put<std::uint64_t>(out, 0, kMagic);
  put<std::uint64_t>(out, 8, index_at);
  put<std::uint64_t>(out, 16, index_entries);
  put<std::uint64_t>(out, 24, names_at);
  put<std::uint64_t>(out, 32, name_blocks);
  put<std::uint32_t>(out, 40, schema_version_);
  put<std::uint32_t>(out, 44, version(2, 0));
  std::memcpy(out.data() + 48, application_.data(), std::min<std::size_t>(application_.size(), 63));
  std::memcpy(out.data() + 112, schema_.data(), std::min<std::size_t>(schema_.size(), 63));
  std::memcpy(out.data() + data_at, data_.data(), data_.size());
  for (std::size_t k = 0; k < index.size(); ++k) {
    const Entry& e = index[k];
    const std::size_t at = index_at + k * kEntryBytes;
    put<std::uint64_t>(out, at, e.frame);
    put<std::uint64_t>(out, at + 8, e.rows);
    put<std::int64_t>(out, at + 16, static_cast<std::int64_t>(data_at + e.data_offset));
    put<std::uint32_t>(out, at + 24, e.cols);
    put<std::uint16_t>(out, at + 28, e.id);
    put<std::uint8_t>(out, at + 30, static_cast<std::uint8_t>(e.type));
  }
  std::memcpy(out.data() + names_at, names.data(), names.size());
  return out;
}

Reader::Reader(const std::string& path) : path_(path) {
  auto corrupt = [&](const std::string& what) {
    return InputError(fmt::format("GSD file '{}' is corrupt: {}", path_, what));
  };
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw InputError(fmt::format("cannot open '{}': {}", path, std::strerror(errno)));
  try {
    if (std::fseek(file_, 0, SEEK_END) != 0) throw InputError(fmt::format("cannot read '{}'", path));
    const long end = std::ftell(file_);
    size_ = end < 0 ? 0 : static_cast<std::uint64_t>(end);
    std::string head(kHeaderBytes, '\0');
    if (size_ < kHeaderBytes || std::fseek(file_, 0, SEEK_SET) != 0 ||
        std::fread(head.data(), 1, kHeaderBytes, file_) != kHeaderBytes || get<std::uint64_t>(head.data()) != kMagic)
      throw InputError(fmt::format("'{}' is not a GSD file", path));
    const auto index_at = get<std::uint64_t>(head.data() + 8);
    const auto index_entries = get<std::uint64_t>(head.data() + 16);
    const auto names_at = get<std::uint64_t>(head.data() + 24);
    const auto name_blocks = get<std::uint64_t>(head.data() + 32);
    schema_version_ = get<std::uint32_t>(head.data() + 40);
    const auto file_version = get<std::uint32_t>(head.data() + 44);
    application_.assign(head.data() + 48, strnlen(head.data() + 48, 64));
    schema_.assign(head.data() + 112, strnlen(head.data() + 112, 64));
    if (file_version < version(1, 0) || file_version >= version(3, 0))
      throw InputError(fmt::format("GSD file '{}' has file layer version {}.{}: jamflow reads 1.x and 2.x", path,
                                   file_version >> 16, file_version & 0xffffu));
    const bool v2 = file_version >= version(2, 0);
    if (name_blocks == 0 || name_blocks > size_ / kNameBlock || names_at > size_ - name_blocks * kNameBlock)
      throw corrupt("the name list lies outside the file");
    if (index_entries > size_ / kEntryBytes || index_at > size_ - index_entries * kEntryBytes)
      throw corrupt("the index lies outside the file");
    std::string names(name_blocks * kNameBlock, '\0');
    if (std::fseek(file_, static_cast<long>(names_at), SEEK_SET) != 0 ||
        std::fread(names.data(), 1, names.size(), file_) != names.size())
      throw corrupt("cannot read the name list");
    if (names.back() != '\0') throw corrupt("the name list is not terminated");
    for (std::size_t at = 0; at < names.size() && names[at] != '\0';) {
      const std::size_t len = strnlen(names.data() + at, names.size() - at);
      names_.emplace_back(names.data() + at, len);
      at += v2 ? len + 1 : kNameBlock;
    }
    std::string index(index_entries * kEntryBytes, '\0');
    if (std::fseek(file_, static_cast<long>(index_at), SEEK_SET) != 0 ||
        std::fread(index.data(), 1, index.size(), file_) != index.size())
      throw corrupt("cannot read the index");
    for (std::uint64_t k = 0; k < index_entries; ++k) {
      const char* e = index.data() + k * kEntryBytes;
      Entry entry{get<std::uint64_t>(e), get<std::uint16_t>(e + 28),
                  Chunk{static_cast<Type>(get<std::uint8_t>(e + 30)), get<std::uint64_t>(e + 8),
                        get<std::uint32_t>(e + 24), get<std::int64_t>(e + 16)}};
      if (entry.chunk.location == 0) break;  // end of the used entries
      const std::size_t width = sizeOf(entry.chunk.type);
      const std::uint64_t cells = entry.chunk.rows * entry.chunk.cols;
      if (width == 0 || get<std::uint8_t>(e + 31) != 0 || entry.id >= names_.size() || entry.chunk.cols == 0 ||
          entry.chunk.location < 0 || entry.frame >= index_entries ||
          (entry.chunk.rows != 0 && cells / entry.chunk.rows != entry.chunk.cols) || cells > size_ / width ||
          static_cast<std::uint64_t>(entry.chunk.location) > size_ - cells * width ||
          (!entries_.empty() && entry.frame < entries_.back().frame))
        throw corrupt(fmt::format("index entry {} is invalid", k));
      entries_.push_back(entry);
    }
    frames_ = entries_.empty() ? 0 : entries_.back().frame + 1;
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

Reader::~Reader() {
  if (file_) std::fclose(file_);
}

const Reader::Chunk* Reader::find(std::uint64_t frame, const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) return nullptr;
  const auto id = static_cast<std::uint16_t>(it - names_.begin());
  auto lo = std::lower_bound(entries_.begin(), entries_.end(), frame,
                             [](const Entry& e, std::uint64_t f) { return e.frame < f; });
  for (; lo != entries_.end() && lo->frame == frame; ++lo)
    if (lo->id == id) return &lo->chunk;
  return nullptr;
}

std::string Reader::readBytes(const Chunk& c, const std::string& name) const {
  std::string out(c.rows * c.cols * sizeOf(c.type), '\0');
  if (std::fseek(file_, static_cast<long>(c.location), SEEK_SET) != 0 ||
      std::fread(out.data(), 1, out.size(), file_) != out.size())
    throw InputError(fmt::format("GSD file '{}': cannot read chunk {}", path_, name));
  return out;
}

std::vector<double> Reader::readAsDouble(const Chunk& c, const std::string& name) const {
  const std::string raw = readBytes(c, name);
  const std::size_t n = c.rows * c.cols, w = sizeOf(c.type);
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const char* p = raw.data() + i * w;
    switch (c.type) {
      case Type::U8: out[i] = get<std::uint8_t>(p); break;
      case Type::U16: out[i] = get<std::uint16_t>(p); break;
      case Type::U32: out[i] = get<std::uint32_t>(p); break;
      case Type::U64: out[i] = static_cast<double>(get<std::uint64_t>(p)); break;
      case Type::I8: out[i] = get<std::int8_t>(p); break;
      case Type::I16: out[i] = get<std::int16_t>(p); break;
      case Type::I32: out[i] = get<std::int32_t>(p); break;
      case Type::I64: out[i] = static_cast<double>(get<std::int64_t>(p)); break;
      case Type::F32: out[i] = get<float>(p); break;
      case Type::F64: out[i] = get<double>(p); break;
    }
  }
  return out;
}

}  // namespace jamflow::gsd
