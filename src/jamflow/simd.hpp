// Lane types for the force kernel: one kernel is written against these (simd::Lanes), and the build picks
// the widest set the host has: AVX-512 (8 doubles), AVX2 + FMA (4 doubles) or plain scalar (1).
// Each type gives arithmetic on W doubles, a lane mask M, and the data movement the kernel, the drift and
// the list build need: gather W 64-byte particle records (x, y, z, R, vx, vy, vz, pad) and transpose them
// into lanes (records are addressed by their offset in doubles, 8 × index, so that the address is one
// scaled-index operand), scatter lanes back into records, masked loads and index compression.
// All operations are IEEE double. rsqrt (1/√a) is a hardware estimate refined by Newton steps
// y ← y (3/2 − a y²/2) to within a few ulp (scalar: 1/√a correctly rounded), so the three types agree per
// pair to ~1e-15 relative; within one build the results are deterministic.
#pragma once

#include <cstddef>
#include <cstdint>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

// GCC 12 reports its own AVX-512 unpack/shuffle/sqrt intrinsics (their _mm512_undefined_pd pass-through
// operand) as "(may be) used uninitialized" once inlined; the operand is never read (the mask is all ones).
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX512F__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

namespace jamflow {

// The force kernel's view of one particle: everything a neighbour's contribution needs, in one cache line.
struct alignas(64) KernelParticle {
  double x, y, z, radius;
  double vx, vy, vz, pad;
};

namespace simd {

struct Scalar {
  using V = double;
  using M = bool;
  static constexpr unsigned W = 1;
  struct Records {  // W gathered particle records, one field per vector
    V x, y, z, radius, vx, vy, vz;
  };
  static V set1(double a) { return a; }
  static V zero() { return 0.0; }
  static V add(V a, V b) { return a + b; }
  static V sub(V a, V b) { return a - b; }
  static V mul(V a, V b) { return a * b; }
  static V div(V a, V b) { return a / b; }
  static V sqrt(V a) { return __builtin_sqrt(a); }
  static V rsqrt(V a) { return 1.0 / __builtin_sqrt(a); }
  static V max(V a, V b) { return a > b ? a : b; }
  static V roundNearest(V a) { return __builtin_nearbyint(a); }
  static M less(V a, V b) { return a < b; }
  static M greater(V a, V b) { return a > b; }
  static M greaterEqual(V a, V b) { return a >= b; }
  static M both(M a, M b) { return a && b; }
  static M either(M a, M b) { return a || b; }
  static bool any(M m) { return m; }
  static unsigned bits(M m) { return m ? 1u : 0u; }  // bit l = lane l
  static V orZero(M m, V a) { return m ? a : 0.0; }
  static M lanesBelowCount(std::uint32_t k, const std::uint32_t* counts) { return k < counts[0]; }
  static V loadu(const double* p) { return *p; }
  static void storeu(double* p, V a) { *p = a; }
  static M firstLanes(std::size_t m) { return m > 0; }
  static M withoutLane(M m, unsigned l) { return l == 0 ? false : m; }
  static V loadFirst(const double* p, M m) { return m ? *p : 0.0; }  // reads only the lanes in m
  // Writes idx[l] for the lanes l in m, in order, to out (room for W needed); returns how many.
  static unsigned compressIndices(std::uint32_t* out, M m, const std::uint32_t* idx) {
    *out = idx[0];
    return m ? 1u : 0u;
  }
  static double sum(V a) { return a; }
  static double maxLane(V a) { return a; }
  static Records gather(const KernelParticle* P, const std::uint32_t* off) {
    const KernelParticle& q = *reinterpret_cast<const KernelParticle*>(&P->x + off[0]);
    return {q.x, q.y, q.z, q.radius, q.vx, q.vy, q.vz};
  }
  // Write W consecutive records out[0..W) from lane vectors (pad = 0).
  static void storeRecords(KernelParticle* out, const Records& r) {
    *out = {r.x, r.y, r.z, r.radius, r.vx, r.vy, r.vz, 0.0};
  }
};

#if defined(__AVX2__) && defined(__FMA__)
struct Avx2 {
  using V = __m256d;
  using M = __m256d;  // all-ones / all-zeros lanes
  static constexpr unsigned W = 4;
  struct Records {  // W gathered particle records, one field per vector
    V x, y, z, radius, vx, vy, vz;
  };
  static V set1(double a) { return _mm256_set1_pd(a); }
  static V zero() { return _mm256_setzero_pd(); }
  static V add(V a, V b) { return _mm256_add_pd(a, b); }
  static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
  static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
  static V div(V a, V b) { return _mm256_div_pd(a, b); }
  static V sqrt(V a) { return _mm256_sqrt_pd(a); }
  static V rsqrt(V a) {  // float estimate (12 bits), three Newton steps: 12 → 24 → 48 → ~53 bits
    V y = _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(a)));
    const V half_a = _mm256_mul_pd(_mm256_set1_pd(0.5), a), three_halves = _mm256_set1_pd(1.5);
    for (int it = 0; it < 3; ++it) y = _mm256_mul_pd(y, _mm256_fnmadd_pd(half_a, _mm256_mul_pd(y, y), three_halves));
    return y;
  }
  static V max(V a, V b) { return _mm256_max_pd(a, b); }
  static V roundNearest(V a) { return _mm256_round_pd(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  static M less(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
  static M greater(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
  static M greaterEqual(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
  static M both(M a, M b) { return _mm256_and_pd(a, b); }
  static M either(M a, M b) { return _mm256_or_pd(a, b); }
  static bool any(M m) { return _mm256_movemask_pd(m) != 0; }
  static unsigned bits(M m) { return static_cast<unsigned>(_mm256_movemask_pd(m)); }  // bit l = lane l
  static V orZero(M m, V a) { return _mm256_and_pd(m, a); }
  static M lanesBelowCount(std::uint32_t k, const std::uint32_t* counts) {
    const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(counts));
    // counts ≤ 512 < 2^31: a signed compare is exact.
    const __m128i below = _mm_cmpgt_epi32(c, _mm_set1_epi32(static_cast<int>(k)));
    return _mm256_castsi256_pd(_mm256_cvtepi32_epi64(below));
  }
  static V loadu(const double* p) { return _mm256_loadu_pd(p); }
  static void storeu(double* p, V a) { _mm256_storeu_pd(p, a); }
  static M firstLanes(std::size_t m) {
    return _mm256_cmp_pd(_mm256_set_pd(3.0, 2.0, 1.0, 0.0), _mm256_set1_pd(static_cast<double>(m)), _CMP_LT_OQ);
  }
  static M withoutLane(M m, unsigned l) {
    return _mm256_and_pd(m, _mm256_cmp_pd(_mm256_set_pd(3.0, 2.0, 1.0, 0.0), _mm256_set1_pd(l), _CMP_NEQ_OQ));
  }
  static V loadFirst(const double* p, M m) { return _mm256_maskload_pd(p, _mm256_castpd_si256(m)); }
  static unsigned compressIndices(std::uint32_t* out, M m, const std::uint32_t* idx) {
    unsigned bits = static_cast<unsigned>(_mm256_movemask_pd(m)), c = 0;
    for (; bits != 0; bits &= bits - 1) out[c++] = idx[__builtin_ctz(bits)];
    return c;
  }
  static double sum(V a) {
    alignas(32) double t[4];
    _mm256_store_pd(t, a);
    return (t[0] + t[1]) + (t[2] + t[3]);
  }
  static double maxLane(V a) {
    alignas(32) double t[4];
    _mm256_store_pd(t, a);
    const double m01 = t[0] > t[1] ? t[0] : t[1], m23 = t[2] > t[3] ? t[2] : t[3];
    return m01 > m23 ? m01 : m23;
  }
  // 4×4 transpose of the rows a, b, c, d (one 32-byte half-record each) into columns.
  static void transpose(V a, V b, V c, V d, V& w, V& x, V& y, V& z) {
    const V ab_lo = _mm256_unpacklo_pd(a, b);  // a0 b0 a2 b2
    const V ab_hi = _mm256_unpackhi_pd(a, b);  // a1 b1 a3 b3
    const V cd_lo = _mm256_unpacklo_pd(c, d);
    const V cd_hi = _mm256_unpackhi_pd(c, d);
    w = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x20);  // a0 b0 c0 d0
    x = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x20);
    y = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x31);
    z = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x31);
  }
  static Records gather(const KernelParticle* P, const std::uint32_t* off) {
    const double* q0 = &P->x + off[0];
    const double* q1 = &P->x + off[1];
    const double* q2 = &P->x + off[2];
    const double* q3 = &P->x + off[3];
    Records r;
    V unused;
    transpose(_mm256_load_pd(q0), _mm256_load_pd(q1), _mm256_load_pd(q2), _mm256_load_pd(q3), r.x, r.y, r.z, r.radius);
    transpose(_mm256_load_pd(q0 + 4), _mm256_load_pd(q1 + 4), _mm256_load_pd(q2 + 4), _mm256_load_pd(q3 + 4), r.vx,
              r.vy, r.vz, unused);
    return r;
  }
  static void storeRecords(KernelParticle* out, const Records& r) {
    V a, b, c, d;
    transpose(r.x, r.y, r.z, r.radius, a, b, c, d);
    _mm256_store_pd(&out[0].x, a);
    _mm256_store_pd(&out[1].x, b);
    _mm256_store_pd(&out[2].x, c);
    _mm256_store_pd(&out[3].x, d);
    transpose(r.vx, r.vy, r.vz, zero(), a, b, c, d);
    _mm256_store_pd(&out[0].vx, a);
    _mm256_store_pd(&out[1].vx, b);
    _mm256_store_pd(&out[2].vx, c);
    _mm256_store_pd(&out[3].vx, d);
  }
};
#endif

#if defined(__AVX512F__) && defined(__AVX512VL__)
struct Avx512 {
  using V = __m512d;
  using M = __mmask8;
  static constexpr unsigned W = 8;
  struct Records {  // W gathered particle records, one field per vector
    V x, y, z, radius, vx, vy, vz;
  };
  static V set1(double a) { return _mm512_set1_pd(a); }
  static V zero() { return _mm512_setzero_pd(); }
  static V add(V a, V b) { return _mm512_add_pd(a, b); }
  static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
  static V mul(V a, V b) { return _mm512_mul_pd(a, b); }
  static V div(V a, V b) { return _mm512_div_pd(a, b); }
  static V sqrt(V a) { return _mm512_sqrt_pd(a); }
  static V rsqrt(V a) {  // 14-bit estimate, two Newton steps: 14 → 28 → ~53 bits
    V y = _mm512_rsqrt14_pd(a);
    const V half_a = _mm512_mul_pd(_mm512_set1_pd(0.5), a), three_halves = _mm512_set1_pd(1.5);
    for (int it = 0; it < 2; ++it) y = _mm512_mul_pd(y, _mm512_fnmadd_pd(half_a, _mm512_mul_pd(y, y), three_halves));
    return y;
  }
  static V max(V a, V b) { return _mm512_max_pd(a, b); }
  static V roundNearest(V a) { return _mm512_roundscale_pd(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  static M less(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ); }
  static M greater(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ); }
  static M greaterEqual(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ); }
  static M both(M a, M b) { return static_cast<M>(a & b); }
  static M either(M a, M b) { return static_cast<M>(a | b); }
  static bool any(M m) { return m != 0; }
  static unsigned bits(M m) { return m; }  // bit l = lane l
  static V orZero(M m, V a) { return _mm512_maskz_mov_pd(m, a); }
  static M lanesBelowCount(std::uint32_t k, const std::uint32_t* counts) {
    const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(counts));
    return _mm256_cmpgt_epu32_mask(c, _mm256_set1_epi32(static_cast<int>(k)));
  }
  static V loadu(const double* p) { return _mm512_loadu_pd(p); }
  static void storeu(double* p, V a) { _mm512_storeu_pd(p, a); }
  static M firstLanes(std::size_t m) { return static_cast<M>(m >= 8 ? 0xFFu : (1u << m) - 1u); }
  static M withoutLane(M m, unsigned l) { return static_cast<M>(m & ~(1u << l)); }
  static V loadFirst(const double* p, M m) { return _mm512_maskz_loadu_pd(m, p); }
  static unsigned compressIndices(std::uint32_t* out, M m, const std::uint32_t* idx) {
    _mm256_mask_compressstoreu_epi32(out, m, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)));
    return static_cast<unsigned>(__builtin_popcount(m));
  }
  static double sum(V a) {
    alignas(64) double t[8];
    _mm512_store_pd(t, a);
    return ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
  }
  static double maxLane(V a) {
    alignas(64) double t[8];
    _mm512_store_pd(t, a);
    double m = t[0];
    for (int l = 1; l < 8; ++l) m = t[l] > m ? t[l] : m;
    return m;
  }
  // 8×8 transpose of doubles: unpack pairs of rows, then two rounds of 128-bit-block shuffles.
  static void transpose(const V (&row)[8], V (&col)[8]) {
    // lo(a,b) = a0 b0 | a2 b2 | a4 b4 | a6 b6,  hi(a,b) = a1 b1 | a3 b3 | a5 b5 | a7 b7  (128-bit blocks)
    const V lo01 = _mm512_unpacklo_pd(row[0], row[1]), hi01 = _mm512_unpackhi_pd(row[0], row[1]);
    const V lo23 = _mm512_unpacklo_pd(row[2], row[3]), hi23 = _mm512_unpackhi_pd(row[2], row[3]);
    const V lo45 = _mm512_unpacklo_pd(row[4], row[5]), hi45 = _mm512_unpackhi_pd(row[4], row[5]);
    const V lo67 = _mm512_unpacklo_pd(row[6], row[7]), hi67 = _mm512_unpackhi_pd(row[6], row[7]);
    // 0x88 picks blocks (0, 2) of each source, 0xDD blocks (1, 3): e.g. a04 = [01c0, 01c4, 23c0, 23c4].
    const V a04 = _mm512_shuffle_f64x2(lo01, lo23, 0x88), a26 = _mm512_shuffle_f64x2(lo01, lo23, 0xDD);
    const V a15 = _mm512_shuffle_f64x2(hi01, hi23, 0x88), a37 = _mm512_shuffle_f64x2(hi01, hi23, 0xDD);
    const V b04 = _mm512_shuffle_f64x2(lo45, lo67, 0x88), b26 = _mm512_shuffle_f64x2(lo45, lo67, 0xDD);
    const V b15 = _mm512_shuffle_f64x2(hi45, hi67, 0x88), b37 = _mm512_shuffle_f64x2(hi45, hi67, 0xDD);
    // Column c = [01c, 23c, 45c, 67c].
    col[0] = _mm512_shuffle_f64x2(a04, b04, 0x88);
    col[4] = _mm512_shuffle_f64x2(a04, b04, 0xDD);
    col[2] = _mm512_shuffle_f64x2(a26, b26, 0x88);
    col[6] = _mm512_shuffle_f64x2(a26, b26, 0xDD);
    col[1] = _mm512_shuffle_f64x2(a15, b15, 0x88);
    col[5] = _mm512_shuffle_f64x2(a15, b15, 0xDD);
    col[3] = _mm512_shuffle_f64x2(a37, b37, 0x88);
    col[7] = _mm512_shuffle_f64x2(a37, b37, 0xDD);
  }
  static Records gather(const KernelParticle* P, const std::uint32_t* off) {
    V row[8], col[8];
    for (int l = 0; l < 8; ++l) row[l] = _mm512_load_pd(&P->x + off[l]);
    transpose(row, col);  // the compiler drops the unused pad column
    return {col[0], col[1], col[2], col[3], col[4], col[5], col[6]};
  }
  static void storeRecords(KernelParticle* out, const Records& r) {
    const V fields[8] = {r.x, r.y, r.z, r.radius, r.vx, r.vy, r.vz, zero()};
    V rec[8];
    transpose(fields, rec);
    for (int l = 0; l < 8; ++l) _mm512_store_pd(&out[l].x, rec[l]);
  }
};
#endif

#if defined(__AVX512F__) && defined(__AVX512VL__)
using Lanes = Avx512;
#elif defined(__AVX2__) && defined(__FMA__)
using Lanes = Avx2;
#else
using Lanes = Scalar;
#endif

// Number of particles the kernel treats at once; the neighbour list groups its rows by it.
inline constexpr unsigned kKernelLanes = Lanes::W;

// A value on the lanes of S with arithmetic operators, so that formulas (a contact law, the kernel's
// geometry) read as the physics, f = k*h - zeta*vn, and are the same text for double (the reference path,
// the measures) and for W pairs at once. A double operand is broadcast to every lane. Each operator is the
// single operation of S, so a formula gives the bits of the same S:: calls in the same order. Both are
// subject to the compiler: GCC contracts a·b + c into one rounding (-ffp-contract=fast, its default for C++)
// where it sees fit, and the same source can contract differently in another inlining context
// (docs/parallel.md); tests that compare two code paths bit for bit catch that.
template <class S>
struct Lane {
  typename S::V v;
  Lane() : v(S::zero()) {}
  Lane(typename S::V x) : v(x) {}  // NOLINT: implicit, so that S:: results mix freely
  friend Lane operator+(Lane a, Lane b) { return S::add(a.v, b.v); }
  friend Lane operator-(Lane a, Lane b) { return S::sub(a.v, b.v); }
  friend Lane operator*(Lane a, Lane b) { return S::mul(a.v, b.v); }
  friend Lane operator/(Lane a, Lane b) { return S::div(a.v, b.v); }
  friend Lane operator+(double a, Lane b) { return S::add(S::set1(a), b.v); }
  friend Lane operator-(double a, Lane b) { return S::sub(S::set1(a), b.v); }
  friend Lane operator*(double a, Lane b) { return S::mul(S::set1(a), b.v); }
  friend Lane operator+(Lane a, double b) { return S::add(a.v, S::set1(b)); }
  friend Lane operator-(Lane a, double b) { return S::sub(a.v, S::set1(b)); }
  friend Lane operator*(Lane a, double b) { return S::mul(a.v, S::set1(b)); }
  Lane& operator+=(Lane b) { return *this = *this + b; }
  Lane& operator-=(Lane b) { return *this = *this - b; }
};
// max and sqrt for both: max(a, b) is a > b ? a : b lane by lane (the hardware max, also for NaN).
template <class S>
Lane<S> max(Lane<S> a, double b) { return S::max(a.v, S::set1(b)); }
template <class S>
Lane<S> sqrt(Lane<S> a) { return S::sqrt(a.v); }
inline double max(double a, double b) { return a > b ? a : b; }
inline double sqrt(double a) { return __builtin_sqrt(a); }

}  // namespace simd
}  // namespace jamflow
