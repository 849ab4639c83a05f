// Shared helpers for the unit tests: deterministic random configurations (no FIRE, no std distributions, so the
// numbers are the same on every platform) and small comparison utilities.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/particles.hpp"

namespace jamflow::test {

// Uniform double in [0,1) from the top 53 bits of mt19937_64 (platform independent).
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
inline double uniformPM(std::mt19937_64& rng) { return 2.0 * uniform01(rng) - 1.0; }

// Box length for n spheres of diameter 1 (mono) or 50:50 diameters 1 and 1.4 (bi) at volume fraction phi.
inline double boxLengthFor(std::size_t n, double phi, bool bi) {
  const double v = bi ? 0.5 * (1.0 + 1.4 * 1.4 * 1.4) : 1.0;
  return std::cbrt(static_cast<double>(n) * 3.14159265358979323846 / 6.0 * v / phi);
}

// Random positions in [0,L)^3 (overlaps allowed: a dense unrelaxed configuration has many contacts),
// lab-frame velocities = streaming profile + uniform noise of amplitude `noise`.
inline Particles randomParticles(std::size_t n, const LeesEdwardsBox& box, std::uint64_t seed, bool bi,
                                 double noise) {
  std::mt19937_64 rng(seed);
  Particles p;
  p.resize(n);
  const double L = box.length();
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = uniform01(rng) * L;
    p.y[i] = uniform01(rng) * L;
    p.z[i] = uniform01(rng) * L;
    p.radius[i] = (bi && i % 2 == 1) ? 0.7 : 0.5;
  }
  for (std::size_t i = 0; i < n; ++i) {
    p.vx[i] = box.streamingVelocityX(p.y[i]) + noise * uniformPM(rng);
    p.vy[i] = noise * uniformPM(rng);
    p.vz[i] = noise * uniformPM(rng);
  }
  return p;
}

// The particles `which` of `from` (positions, velocities, radii), in that order.
template <class Index>
Particles subset(const Particles& from, const std::vector<Index>& which) {
  Particles q;
  q.mass = from.mass;
  q.resize(which.size());
  for (std::size_t k = 0; k < which.size(); ++k) {
    const std::size_t i = which[k];
    q.x[k] = from.x[i], q.y[k] = from.y[i], q.z[k] = from.z[i];
    q.vx[k] = from.vx[i], q.vy[k] = from.vy[i], q.vz[k] = from.vz[i];
    q.radius[k] = from.radius[i];
  }
  return q;
}

inline VelocityView velocities(const Particles& p) { return VelocityView{p.vx.data(), p.vy.data(), p.vz.data()}; }

inline double maxAbs(const std::vector<double>& a) {
  double m = 0.0;
  for (double v : a) m = std::max(m, std::abs(v));
  return m;
}

}  // namespace jamflow::test
