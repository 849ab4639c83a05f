// Particles: structure-of-arrays state of N spheres.
//   position r (double, wrapped into the box), lab-frame velocity ṙ, force F, radius R, mass M (uniform),
//   image counts (box crossings), id (stable label; storage order changes at every spatial sort),
//   nonaffine δr = ∫ v dt with v = ṙ − γ̇(y − L/2) e_x (integrated every step),
//   displacement since the last neighbour-list build (same integrand, reset at each build).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace jamflow {

struct Particles {
  std::vector<double> x, y, z;     // positions
  std::vector<double> vx, vy, vz;  // lab-frame velocities
  std::vector<double> fx, fy, fz;  // forces from the last evaluation
  std::vector<double> radius;
  std::vector<std::int32_t> ix, iy, iz;  // image counts
  std::vector<std::int64_t> id;
  std::vector<double> dx_na, dy_na, dz_na;  // nonaffine displacement ∫v dt since the start of the run
  std::vector<double> dx_nl, dy_nl, dz_nl;  // nonaffine displacement since the last list build
  double mass = 1.0;

  std::size_t size() const { return x.size(); }

  void resize(std::size_t n) {
    for (auto* v : realArrays()) v->assign(n, 0.0);
    ix.assign(n, 0);
    iy.assign(n, 0);
    iz.assign(n, 0);
    id.resize(n);
    for (std::size_t i = 0; i < n; ++i) id[i] = static_cast<std::int64_t>(i);
  }

  // Every per-particle array of doubles, for generic permutation and serialisation.
  // (std::array: no allocation, as these are used at every neighbour-list rebuild.)
  std::array<std::vector<double>*, 16> realArrays() {
    return {&x, &y, &z, &vx, &vy, &vz, &fx, &fy, &fz, &radius, &dx_na, &dy_na, &dz_na, &dx_nl, &dy_nl, &dz_nl};
  }
  std::array<std::vector<std::int32_t>*, 3> intArrays() { return {&ix, &iy, &iz}; }
  std::array<const std::vector<double>*, 16> realArrays() const {
    return {&x, &y, &z, &vx, &vy, &vz, &fx, &fy, &fz, &radius, &dx_na, &dy_na, &dz_na, &dx_nl, &dy_nl, &dz_nl};
  }
  std::array<const std::vector<std::int32_t>*, 3> intArrays() const { return {&ix, &iy, &iz}; }

  // Slot k becomes a copy of particle i of `from` (every array).
  void copyParticle(const Particles& from, std::size_t i, std::size_t k) {
    const auto src = from.realArrays();
    const auto dst = realArrays();
    for (std::size_t a = 0; a < dst.size(); ++a) (*dst[a])[k] = (*src[a])[i];
    const auto src_i = from.intArrays();
    const auto dst_i = intArrays();
    for (std::size_t a = 0; a < dst_i.size(); ++a) (*dst_i[a])[k] = (*src_i[a])[i];
    id[k] = from.id[i];
  }

  // Reorder storage so that new slot k holds old particle order[k]. `scratch_*` avoid allocation.
  void permute(const std::vector<std::uint32_t>& order, std::vector<double>& scratch_real,
               std::vector<std::int64_t>& scratch_id);

  double maxRadius() const;
};

}  // namespace jamflow
