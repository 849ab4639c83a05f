// BinaryWriter / BinaryReader: jamflow's one binary serialiser (checkpoint payloads, and the on-the-fly analysis
// state inside them, analysis/state_io.hpp). Little-endian host layout:
//   pod<T>      the bytes of T
//   vec<T>      u64 count, then the count values' bytes
//   str         u64 length, then the characters
// The writer hands its bytes to a sink and keeps their count and CRC-32; the reader takes them from memory or
// from a file (then with a running CRC-32) and checks every length against the bytes that remain, failing with
// `context` + ": " + what as an InputError.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"

namespace jamflow {

class BinaryWriter {
 public:
  using Sink = std::function<void(const char*, std::size_t)>;
  // checksum = false: no CRC (a nested block whose bytes the outer writer checksums anyway).
  explicit BinaryWriter(Sink sink, bool checksum = true) : sink_(std::move(sink)), checksum_(checksum) {}
  template <class T>
  void pod(const T& v) {
    bytes(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    bytes(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    bytes(s.data(), s.size());
  }
  void bytes(const char* d, std::size_t n) {
    if (n == 0) return;  // an empty vector's data() may be null, which fwrite and memcpy must not see
    if (checksum_) crc_ = crc32(d, n, crc_);
    size_ += n;
    sink_(d, n);
  }
  std::uint32_t crc() const { return crc_; }
  std::uint64_t size() const { return size_; }

 private:
  Sink sink_;
  bool checksum_ = true;
  std::uint32_t crc_ = 0;
  std::uint64_t size_ = 0;
};

class BinaryReader {
 public:
  BinaryReader(const char* d, std::size_t n, std::string context) : mem_(d), size(n), context_(std::move(context)) {}
  BinaryReader(std::FILE* f, std::size_t n, std::string context) : file_(f), size(n), context_(std::move(context)) {}
  template <class T>
  T pod() {
    T v;
    need(sizeof(T));
    get(&v, sizeof(T));
    return v;
  }
  template <class T>
  void vec(std::vector<T>& v, std::size_t expected = SIZE_MAX) {
    const auto n = pod<std::uint64_t>();
    if (expected != SIZE_MAX && n != expected) fail("array length does not match the configuration");
    if (n > (size - pos) / sizeof(T)) fail("an array is longer than the payload (corrupt length)");
    v.resize(n);
    if (n > 0) get(v.data(), n * sizeof(T));
  }
  template <class T>
  void array(T* dst, std::size_t count) {
    need(count * sizeof(T));
    if (count > 0) get(dst, count * sizeof(T));
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s(n, '\0');
    if (n > 0) get(s.data(), n);
    return s;
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(context_ + ": " + what); }
  void need(std::size_t n) const {
    if (n > size - pos) fail("payload shorter than its contents (truncated)");
  }
  std::uint32_t crc() const { return crc_; }
  bool done() const { return pos == size; }

 private:
  void get(void* dst, std::size_t n) {
    if (mem_) {
      std::memcpy(dst, mem_ + pos, n);
    } else {
      if (std::fread(dst, 1, n, file_) != n) fail("read error or file shorter than its header says");
      crc_ = crc32(dst, n, crc_);
    }
    pos += n;
  }
  const char* mem_ = nullptr;
  std::FILE* file_ = nullptr;
  std::uint32_t crc_ = 0;

 public:
  std::size_t size;
  std::size_t pos = 0;

 private:
  std::string context_;
};

}  // namespace jamflow
