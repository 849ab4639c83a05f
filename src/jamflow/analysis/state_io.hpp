// StateWriter / StateReader: the on-the-fly analysis state as a flat vector<double> (the checkpoint's opaque
// analysis block), written and read through the one binary serialiser (serial.hpp) in 8-byte words: doubles and
// integers by bit pattern (so the round trip is exact), arrays as a u64 count and their values, float arrays
// padded to an even count (two floats per word).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "jamflow/errors.hpp"
#include "jamflow/serial.hpp"

namespace jamflow::analysis {

class StateWriter {
 public:
  // Where the words go: `out` (default); counted only (a first pass, so that the real one can reserve `out`
  // exactly: grown by doubling, a state of tens of MB would pass through twice its size); or a sink, in order
  // and in batches of at most kBatch words, instead of `out` (the checkpoint streams the state without a copy).
  using Sink = std::function<void(const double*, std::size_t)>;
  explicit StateWriter(bool counting_only = false) : counting_(counting_only) {}
  explicit StateWriter(Sink sink) : sink_(std::move(sink)) { buffer_.resize(kBatch); }
  StateWriter(const StateWriter&) = delete;
  StateWriter& operator=(const StateWriter&) = delete;
  void num(double v) { w_.pod(v); }
  void u64(std::uint64_t v) { w_.pod(v); }
  void i64(std::int64_t v) { w_.pod(v); }
  void vec(const std::vector<double>& v) { w_.vec(v); }
  void vec(const std::vector<std::int64_t>& v) { w_.vec(v); }
  void vec(const std::vector<float>& v) {  // two floats per word: an odd count is padded with a zero
    w_.pod(static_cast<std::uint64_t>(v.size()));
    w_.bytes(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
    if (v.size() % 2 != 0) w_.pod(0.0f);
  }
  // Words written (or counted) so far.
  std::size_t size() const { return bytes_ / sizeof(double); }
  void reserve(std::size_t words) { out.reserve(words); }
  // Hands the words still buffered to the sink (call once at the end).
  void flush() {
    if (sink_ && used_ > 0) sink_(buffer_.data(), used_ / sizeof(double));
    used_ = 0;
  }
  std::vector<double> out;

 private:
  static constexpr std::size_t kBatch = 4096;
  void take(const char* d, std::size_t n) {
    const std::size_t at = bytes_;
    bytes_ += n;
    if (counting_) return;
    if (!sink_) {
      out.resize((bytes_ + sizeof(double) - 1) / sizeof(double));
      std::memcpy(reinterpret_cast<char*>(out.data()) + at, d, n);
      return;
    }
    while (n > 0) {
      const std::size_t piece = std::min(n, kBatch * sizeof(double) - used_);
      std::memcpy(reinterpret_cast<char*>(buffer_.data()) + used_, d, piece);
      used_ += piece;
      d += piece;
      n -= piece;
      if (used_ == kBatch * sizeof(double)) flush();
    }
  }
  bool counting_ = false;
  Sink sink_;
  std::vector<double> buffer_;
  std::size_t bytes_ = 0, used_ = 0;
  BinaryWriter w_{[this](const char* d, std::size_t n) { take(d, n); }, false};
};

class StateReader {
 public:
  explicit StateReader(const std::vector<double>& in)
      : r_(reinterpret_cast<const char*>(in.data()), in.size() * sizeof(double), kContext) {}
  double num() { return r_.pod<double>(); }
  std::uint64_t u64() { return r_.pod<std::uint64_t>(); }
  std::int64_t i64() { return r_.pod<std::int64_t>(); }
  void vec(std::vector<double>& v) { r_.vec(v); }
  void vec(std::vector<std::int64_t>& v) { r_.vec(v); }
  void vec(std::vector<float>& v) {
    const auto n = u64();
    r_.need(((n + 1) / 2) * sizeof(double));
    v.resize(n);
    r_.array(v.data(), n);
    if (n % 2 != 0) (void)r_.pod<float>();  // the padding
  }
  // Size-checked variant: the array must have the expected length.
  template <class T>
  void vecExpect(std::vector<T>& v, std::size_t expected, const char* what) {
    vec(v);
    if (v.size() != expected) fail(std::string(what) + " has the wrong length");
  }
  bool done() const { return r_.done(); }
  [[noreturn]] static void fail(const std::string& what) { throw InputError(std::string(kContext) + ": " + what); }

 private:
  static constexpr const char* kContext = "checkpoint: on-the-fly analysis state is unusable";
  BinaryReader r_;
};

}  // namespace jamflow::analysis
