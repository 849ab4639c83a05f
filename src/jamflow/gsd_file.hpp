// GSD file layer, version 2.0: the container of HOOMD-blue's trajectories (GSD = "general simulation data",
// https://gsd.readthedocs.io), written and read here without the gsd C library, which Debian does not ship as a
// library for C or C++ (only inside its Python module python3-gsd, which the tests use to check these files).
// The layer is small enough to write by hand; this file follows the layout of the reference implementation
// (gsd/gsd.h and gsd/gsd.c of glotzerlab/gsd, file versions 1.0 and 2.0), all little endian:
//   header, 256 bytes at offset 0:
//     u64 magic 0x65DF65DF65DF65DF | u64 index_location | u64 index_allocated_entries | u64 namelist_location |
//     u64 namelist_allocated_entries (namelist bytes / 64) | u32 schema_version | u32 gsd_version |
//     char application[64] | char schema[64] | char reserved[80]          (versions: major << 16 | minor)
//   index: index_allocated_entries entries of 32 bytes, the used ones first, sorted by (frame, id) (version 2);
//     an entry with location 0 ends the list:
//     u64 frame | u64 N (rows) | i64 location (byte offset of the data) | u32 M (columns) | u16 id (name's
//     position in the namelist) | u8 type (1..10: u8 u16 u32 u64 i8 i16 i32 i64 f32 f64) | u8 flags (0)
//   namelist: namelist_allocated_entries × 64 bytes; version 2: the chunk names, each ended by one NUL, then
//     NUL bytes (the last byte must be NUL); version 1: one name per 64-byte slot.
//   data chunks: N × M values of the type, row major, anywhere in the file (here: after the header).
// A frame is the set of entries with the same frame number; the frame count is the last entry's frame + 1.
// Schema conventions (names, types, defaults) belong to the caller (interchange.cpp: schema "hoomd").
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace jamflow::gsd {

enum class Type : std::uint8_t { U8 = 1, U16, U32, U64, I8, I16, I32, I64, F32, F64 };
std::size_t sizeOf(Type t);  // 0 for an unknown type

// Builds a one-or-more-frame file in memory: chunks are added frame by frame (frames in increasing order).
class Writer {
 public:
  Writer(std::string application, std::string schema, std::uint32_t schema_major, std::uint32_t schema_minor);
  // Adds chunk `name` of `rows` × `cols` values of type `type` (raw little-endian bytes) to frame `frame`.
  void add(std::uint64_t frame, const std::string& name, Type type, std::uint64_t rows, std::uint32_t cols,
           const void* data);
  template <class T>
  void add(std::uint64_t frame, const std::string& name, Type type, const std::vector<T>& values, std::uint32_t cols) {
    add(frame, name, type, values.size() / cols, cols, values.data());
  }
  // The complete file.
  std::string bytes() const;

 private:
  struct Entry {
    std::uint64_t frame, rows;
    std::uint32_t cols;
    std::uint16_t id;
    Type type;
    std::size_t data_offset;  // into data_
  };
  std::string application_, schema_;
  std::uint32_t schema_version_;
  std::vector<std::string> names_;
  std::vector<Entry> entries_;
  std::string data_;
};

// Reads a GSD file of version 1.x or 2.x; every problem (not a GSD file, a corrupt header, index or namelist,
// a chunk past the end of the file) throws InputError naming the file.
class Reader {
 public:
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& schema() const { return schema_; }
  const std::string& application() const { return application_; }
  std::uint32_t schemaMajor() const { return schema_version_ >> 16; }
  std::uint32_t schemaMinor() const { return schema_version_ & 0xffffu; }
  std::uint64_t frames() const { return frames_; }

  struct Chunk {
    Type type;
    std::uint64_t rows;
    std::uint32_t cols;
    std::int64_t location;
  };
  // The chunk `name` of frame `frame`, or nullptr when that frame has none.
  const Chunk* find(std::uint64_t frame, const std::string& name) const;
  // The chunk's values converted to double (integers and floats alike), rows × cols.
  std::vector<double> readAsDouble(const Chunk& c, const std::string& name) const;
  // The chunk's raw bytes.
  std::string readBytes(const Chunk& c, const std::string& name) const;

 private:
  struct Entry {
    std::uint64_t frame;
    std::uint16_t id;
    Chunk chunk;
  };
  std::string path_, application_, schema_;
  std::uint32_t schema_version_ = 0;
  std::uint64_t frames_ = 0;
  std::vector<std::string> names_;
  std::vector<Entry> entries_;  // sorted by frame (then id for version 2)
  std::FILE* file_ = nullptr;
  std::uint64_t size_ = 0;
};

}  // namespace jamflow::gsd
