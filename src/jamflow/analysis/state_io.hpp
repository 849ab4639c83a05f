// StateWriter / StateReader: the on-the-fly analysis state as a flat vector<double> (the checkpoint's opaque
// analysis block). Integers and floats are stored by bit pattern (memcpy), so the round trip is exact.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "jamflow/errors.hpp"

namespace jamflow::analysis {

class StateWriter {
 public:
  // counting_only: measure the size only (a first pass, so that the real one can reserve it exactly: grown by
  // doubling, a state of tens of MB would pass through twice its size). A sink: every value goes there, in
  // order, instead of into `out` (the checkpoint streams the state without a copy).
  using Sink = std::function<void(const double*, std::size_t)>;
  explicit StateWriter(bool counting_only = false) : counting_(counting_only) {}
  explicit StateWriter(Sink sink) : sink_(std::move(sink)) {}
  void num(double v) { put(v); }
  void u64(std::uint64_t v) {
    double d;
    std::memcpy(&d, &v, sizeof d);
    put(d);
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void vec(const std::vector<double>& v) {
    u64(v.size());
    if (counting_)
      counted_ += v.size();
    else if (sink_) {
      flush();
      sink_(v.data(), v.size());
    } else {
      out.insert(out.end(), v.begin(), v.end());
    }
  }
  void vec(const std::vector<std::int64_t>& v) {
    u64(v.size());
    for (std::int64_t x : v) i64(x);
  }
  void vec(const std::vector<float>& v) {  // two floats per double
    u64(v.size());
    for (std::size_t i = 0; i < v.size(); i += 2) {
      float pair[2] = {v[i], i + 1 < v.size() ? v[i + 1] : 0.0f};
      double d;
      std::memcpy(&d, pair, sizeof d);
      put(d);
    }
  }
  std::size_t size() const { return counting_ ? counted_ : out.size(); }
  // Hands the values still buffered to the sink (call once at the end).
  void flush() {
    if (sink_ && !buffer_.empty()) sink_(buffer_.data(), buffer_.size());
    buffer_.clear();
  }
  std::vector<double> out;

 private:
  void put(double d) {
    if (counting_)
      ++counted_;
    else if (sink_) {
      buffer_.push_back(d);  // single values in batches: the sink may checksum and write each call
      if (buffer_.size() == 4096) flush();
    } else {
      out.push_back(d);
    }
  }
  bool counting_ = false;
  Sink sink_;
  std::vector<double> buffer_;
  std::size_t counted_ = 0;
};

class StateReader {
 public:
  explicit StateReader(const std::vector<double>& in) : in_(in) {}
  double num() {
    need(1);
    return in_[pos_++];
  }
  std::uint64_t u64() {
    const double d = num();
    std::uint64_t v;
    std::memcpy(&v, &d, sizeof v);
    return v;
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  void vec(std::vector<double>& v) {
    const std::uint64_t n = u64();
    need(n);
    v.assign(in_.begin() + static_cast<std::ptrdiff_t>(pos_), in_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
  }
  void vec(std::vector<std::int64_t>& v) {
    const std::uint64_t n = u64();
    need(n);
    v.resize(n);
    for (auto& x : v) x = i64();
  }
  void vec(std::vector<float>& v) {
    const std::uint64_t n = u64();
    const std::uint64_t words = (n + 1) / 2;
    need(words);
    v.resize(n);
    for (std::uint64_t w = 0; w < words; ++w) {
      float pair[2];
      const double d = in_[pos_++];
      std::memcpy(pair, &d, sizeof d);
      v[2 * w] = pair[0];
      if (2 * w + 1 < n) v[2 * w + 1] = pair[1];
    }
  }
  // Size-checked variant: the array must have the expected length.
  template <class T>
  void vecExpect(std::vector<T>& v, std::size_t expected, const char* what) {
    vec(v);
    if (v.size() != expected) fail(std::string(what) + " has the wrong length");
  }
  bool done() const { return pos_ == in_.size(); }
  [[noreturn]] static void fail(const std::string& what) {
    throw InputError("checkpoint: on-the-fly analysis state is unusable: " + what);
  }

 private:
  void need(std::uint64_t n) const {
    if (n > in_.size() - pos_) fail("truncated");
  }
  const std::vector<double>& in_;
  std::size_t pos_ = 0;
};

}  // namespace jamflow::analysis
