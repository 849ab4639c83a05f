// System: initial state, FIRE relaxation, and the velocity-Verlet step (equations in system.hpp).
#include "jamflow/system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <omp.h>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {
// Uniform double in [0,1) from 53 random bits: the same on every platform (unlike std distributions).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

System::System(const Config& cfg)
    : cfg_(cfg),
      box_(cfg.boxLength(), cfg.rate),
      list_(cfg.largeDiameter(), cfg.skin),
      law_{ContactLaw::kindNamed(cfg.contact_law), cfg.k, cfg.zeta, cfg.clip_attractive},
      dt_(cfg.dt) {
  sllod_ = cfg.driving == "sllod";
  p_.mass = cfg.mass;
  p_.resize(static_cast<std::size_t>(cfg.n));
  for (std::size_t i = 0; i < p_.size(); ++i)
    p_.radius[i] = 0.5 * ((cfg.dispersity == "bi" && (i % 2 == 1)) ? 1.4 : 1.0);
  packed_.resize(p_.size());
  packed_stale_ = true;
}

void System::initialiseRandom(std::uint64_t seed, bool quiet) {
  settle();
  std::mt19937_64 rng(seed);
  const double L = box_.length();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.x[i] = uniform01(rng) * L;
    p_.y[i] = uniform01(rng) * L;
    p_.z[i] = uniform01(rng) * L;
  }
  relaxOverlaps(quiet);
  setUniformShearVelocities();
  for (auto* a : {&p_.dx_na, &p_.dy_na, &p_.dz_na}) std::fill(a->begin(), a->end(), 0.0);
  evaluateForces(false);
}

void System::setUniformShearVelocities() {
  settle();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.vx[i] = sllod_ ? 0.0 : box_.streamingVelocityX(p_.y[i]);
    p_.vy[i] = 0.0;
    p_.vz[i] = 0.0;
  }
}

void System::applyConfig(const Config& cfg) {
  settle();
  std::vector<double> fluct(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) fluct[i] = fluctuationVx(i);
  const double strain = box_.strain();
  box_ = LeesEdwardsBox(box_.length(), cfg.rate);
  box_.setStrain(strain);
  sllod_ = cfg.driving == "sllod";
  for (std::size_t i = 0; i < p_.size(); ++i) p_.vx[i] = fluct[i] + (sllod_ ? 0.0 : box_.streamingVelocityX(p_.y[i]));
  law_ = ContactLaw{ContactLaw::kindNamed(cfg.contact_law), cfg.k, cfg.zeta, cfg.clip_attractive};
  dt_ = cfg.dt;
  if (cfg.skin != cfg_.skin) {
    list_ = NeighborList(cfg.largeDiameter(), cfg.skin);
    rebuildList();
  }
  cfg_ = cfg;
}

// FIRE (Bitzek et al., PRL 97, 170201, 2006) on the elastic energy only, at zero strain, until the largest
// force is below 1e-4 k d or 1000 iterations. At φ near jamming some residual overlap may remain.
void System::relaxOverlaps(bool quiet) {
  const ContactLaw saved = law_;
  law_.zeta = 0.0;
  const double rate = box_.shearRate();
  box_ = LeesEdwardsBox(box_.length(), 0.0);
  const std::size_t n = p_.size();
  for (auto* a : {&p_.vx, &p_.vy, &p_.vz}) std::fill(a->begin(), a->end(), 0.0);
  rebuildList();
  evaluateForces(false);
  double dt = 0.05;
  const double dt_max = 0.2;
  double alpha = 0.1;
  int since_negative = 0;
  int iter = 0;
  double fmax = 0.0;
  for (; iter < 1000; ++iter) {
    double power = 0, vnorm2 = 0, fnorm2 = 0;
    fmax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      power += p_.fx[i] * p_.vx[i] + p_.fy[i] * p_.vy[i] + p_.fz[i] * p_.vz[i];
      vnorm2 += p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
      const double f2 = p_.fx[i] * p_.fx[i] + p_.fy[i] * p_.fy[i] + p_.fz[i] * p_.fz[i];
      fnorm2 += f2;
      fmax = std::max(fmax, f2);
    }
    fmax = std::sqrt(fmax);
    if (fmax < 1e-4 * law_.k) break;
    const double mix = fnorm2 > 0 ? alpha * std::sqrt(vnorm2 / fnorm2) : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      p_.vx[i] = (1 - alpha) * p_.vx[i] + mix * p_.fx[i];
      p_.vy[i] = (1 - alpha) * p_.vy[i] + mix * p_.fy[i];
      p_.vz[i] = (1 - alpha) * p_.vz[i] + mix * p_.fz[i];
    }
    if (power > 0) {
      if (++since_negative > 5) {
        dt = std::min(dt * 1.1, dt_max);
        alpha *= 0.99;
      }
    } else {
      since_negative = 0;
      dt *= 0.5;
      alpha = 0.1;
      for (auto* a : {&p_.vx, &p_.vy, &p_.vz}) std::fill(a->begin(), a->end(), 0.0);
    }
    // Semi-implicit Euler step of the fictitious dynamics.
    double max_disp2 = 0.0, max_step2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      p_.vx[i] += dt * p_.fx[i] / p_.mass;
      p_.vy[i] += dt * p_.fy[i] / p_.mass;
      p_.vz[i] += dt * p_.fz[i] / p_.mass;
      const double ddx = dt * p_.vx[i], ddy = dt * p_.vy[i], ddz = dt * p_.vz[i];
      p_.x[i] += ddx;
      p_.y[i] += ddy;
      p_.z[i] += ddz;
      p_.dx_nl[i] += ddx;
      p_.dy_nl[i] += ddy;
      p_.dz_nl[i] += ddz;
      max_disp2 = std::max(max_disp2, p_.dx_nl[i] * p_.dx_nl[i] + p_.dy_nl[i] * p_.dy_nl[i] + p_.dz_nl[i] * p_.dz_nl[i]);
      max_step2 = std::max(max_step2, ddx * ddx + ddy * ddy + ddz * ddz);
      box_.wrap(p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.ix[i], p_.iy[i], p_.iz[i]);
    }
    list_.addTravel(std::sqrt(max_step2));
    if (list_.needsRebuild(max_disp2, box_)) rebuildList();
    evaluateForces(false);
  }
  if (!quiet) std::fprintf(stderr, "jamflow: relaxed overlaps with FIRE: %d iterations, max force %.3g\n", iter, fmax);
  law_ = saved;
  box_ = LeesEdwardsBox(box_.length(), rate);
  for (auto* a : {&p_.ix, &p_.iy, &p_.iz}) std::fill(a->begin(), a->end(), 0);
  rebuildList();
}

void System::rebuildList() {
  if (domain_ != nullptr) {
    domain_->rebuild(p_, list_, box_);  // the particles change: the records follow
    packed_.resize(p_.size());
    packed_stale_ = true;
  } else {
    list_.build(p_, box_);
  }
  for (auto* a : {&p_.dx_nl, &p_.dy_nl, &p_.dz_nl}) std::fill(a->begin(), a->end(), 0.0);
}

void System::setDomain(Domain* domain) {
  settle();
  domain_ = domain;
  packed_.resize(p_.size());
  packed_.shrink_to_fit();  // a rank's part of a copy of the whole
  packed_stale_ = true;
}

ContactMeasures System::evaluateForces(bool measure) {
  settle();
  if (list_.builds() == 0) rebuildList();
  packState(0.0);
  if (list_.needsNearPartition(box_)) partitionNear();
  const ContactMeasures m = computeForcesPacked(packed_, p_, list_, box_, law_, measure, 0.0);
  if (domain_ != nullptr) domain_->refreshGhosts(p_, false);
  return m;
}

void System::packState(double half_dt) {
  packed_stale_ = false;
  const std::size_t n = p_.size();
  const double kick = half_dt / p_.mass;
  KernelParticle* __restrict out = packed_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    // Lab-frame predicted velocity; for SLLOD the peculiar velocity plus the streaming profile.
    const double vy = p_.vy[i] + kick * p_.fy[i];
    const double vx = sllod_ ? p_.vx[i] + half_dt * (p_.fx[i] / p_.mass + box_.sllodAccelerationX(p_.vy[i])) +
                                   box_.streamingVelocityX(p_.y[i])
                             : p_.vx[i] + kick * p_.fx[i];
    out[i] = {p_.x[i], p_.y[i], p_.z[i], p_.radius[i], vx, vy, p_.vz[i] + kick * p_.fz[i], 0.0};
  }
}

namespace {

// Raw views of the arrays the drift reads and writes.
struct DriftArrays {
  double *x, *y, *z, *vx, *vy, *vz;
  const double *fx, *fy, *fz;
  double *nax, *nay, *naz, *nlx, *nly, *nlz;
  std::int32_t *imx, *imy, *imz;
  KernelParticle* packed;
};

// Drift of the W particles starting at i (lane type S; the scalar type does one), equations in system.hpp.
// Wrapping is rare (a few particles per step cross a face): it is done lane by lane by the box, only in
// vectors where some particle left the box.
// With KickPending, the previous step's closing half kick comes first: v ← v + kick F, as in the kernel.
// The positions (and radii) are read from the packed records, which hold the same values as x, y, z; with
// WritePositions the new positions go to x, y, z as well as to the records.
// Always inlined: called from the vector loop and for the padded last vector, GCC would otherwise make it a call
// per vector in the hot loop (measured 10 % slower, bench/RESULTS.md).
template <class S, bool Sllod, bool KickPending, bool WritePositions>
[[gnu::always_inline]] inline void driftLanes(const DriftArrays& a, std::size_t i, const LeesEdwardsBox& box,
                                              double dt, double inv_m, double kick, typename S::V& max_disp2,
                                              typename S::V& max_step2) {
  using V = typename S::V;
  std::uint32_t own[S::W];
  for (unsigned l = 0; l < S::W; ++l) own[l] = NeighborList::kRecordStride * static_cast<std::uint32_t>(i + l);
  const typename S::Records was = S::gather(a.packed, own);
  const V half = S::set1(0.5 * dt), step = S::set1(dt), im = S::set1(inv_m);
  const V fx = S::loadu(a.fx + i), fy = S::loadu(a.fy + i), fz = S::loadu(a.fz + i);
  V vx0 = S::loadu(a.vx + i), vy0 = S::loadu(a.vy + i), vz0 = S::loadu(a.vz + i);
  if constexpr (KickPending) {
    const V kick_v = S::set1(kick);
    vx0 = S::add(vx0, S::mul(kick_v, fx));
    vy0 = S::add(vy0, S::mul(kick_v, fy));
    vz0 = S::add(vz0, S::mul(kick_v, fz));
  }
  const V ay = S::mul(fy, im), az = S::mul(fz, im);
  V ax = S::mul(fx, im);
  if constexpr (Sllod) ax = S::add(ax, box.sllodAccelerationXLanes<S>(vy0));
  const V hx = S::add(vx0, S::mul(half, ax));
  const V hy = S::add(vy0, S::mul(half, ay));
  const V hz = S::add(vz0, S::mul(half, az));
  const V y0 = was.y;
  const V u_mid = box.streamingVelocityXLanes<S>(S::add(y0, S::mul(half, hy)));
  // Nonaffine displacement over the straight drift: (lab velocity − streaming velocity at mid-step) dt.
  const V ddx = S::mul(Sllod ? hx : S::sub(hx, u_mid), step);
  const V ddy = S::mul(hy, step), ddz = S::mul(hz, step);
  S::storeu(a.nax + i, S::add(S::loadu(a.nax + i), ddx));
  S::storeu(a.nay + i, S::add(S::loadu(a.nay + i), ddy));
  S::storeu(a.naz + i, S::add(S::loadu(a.naz + i), ddz));
  const V nlx = S::add(S::loadu(a.nlx + i), ddx);
  const V nly = S::add(S::loadu(a.nly + i), ddy);
  const V nlz = S::add(S::loadu(a.nlz + i), ddz);
  S::storeu(a.nlx + i, nlx);
  S::storeu(a.nly + i, nly);
  S::storeu(a.nlz + i, nlz);
  max_disp2 = S::max(max_disp2, S::add(S::add(S::mul(nlx, nlx), S::mul(nly, nly)), S::mul(nlz, nlz)));
  max_step2 = S::max(max_step2, S::add(S::add(S::mul(ddx, ddx), S::mul(ddy, ddy)), S::mul(ddz, ddz)));
  const V lab_hx = Sllod ? S::add(hx, u_mid) : hx;
  V px = S::add(was.x, S::mul(step, lab_hx));
  V py = S::add(y0, S::mul(step, hy));
  V pz = S::add(was.z, S::mul(step, hz));
  V wx = hx;
  if (S::any(box.outsideLanes<S>(px, py, pz))) {
    alignas(64) double tx[S::W], ty[S::W], tz[S::W], tv[S::W];
    S::storeu(tx, px);
    S::storeu(ty, py);
    S::storeu(tz, pz);
    S::storeu(tv, wx);
    for (unsigned l = 0; l < S::W; ++l) {
      if constexpr (Sllod)
        box.wrapPeculiar(tx[l], ty[l], tz[l], a.imx[i + l], a.imy[i + l], a.imz[i + l]);
      else
        box.wrap(tx[l], ty[l], tz[l], tv[l], a.imx[i + l], a.imy[i + l], a.imz[i + l]);
    }
    px = S::loadu(tx);
    py = S::loadu(ty);
    pz = S::loadu(tz);
    wx = S::loadu(tv);
  }
  if constexpr (WritePositions) {
    S::storeu(a.x + i, px);
    S::storeu(a.y + i, py);
    S::storeu(a.z + i, pz);
  }
  S::storeu(a.vx + i, wx);
  S::storeu(a.vy + i, hy);
  S::storeu(a.vz + i, hz);
  // Predicted velocity for the kernel (lab frame; for SLLOD the peculiar velocity plus the streaming profile).
  const V pred_x = Sllod ? S::add(S::add(wx, S::mul(half, S::add(S::mul(fx, im), box.sllodAccelerationXLanes<S>(hy)))),
                                  box.streamingVelocityXLanes<S>(py))
                         : S::add(wx, S::mul(half, ax));
  S::storeRecords(a.packed + i, {px, py, pz, was.radius, pred_x, S::add(hy, S::mul(half, ay)),
                                 S::add(hz, S::mul(half, az))});
}

}  // namespace

template <bool Sllod, bool KickPending, bool WritePositions>
System::DriftMaxima System::drift(double dt) {
  using L = simd::Lanes;
  const std::size_t n = p_.size();
  const DriftArrays a{p_.x.data(),     p_.y.data(),     p_.z.data(),     p_.vx.data(),    p_.vy.data(),
                      p_.vz.data(),    p_.fx.data(),    p_.fy.data(),    p_.fz.data(),
                      p_.dx_na.data(), p_.dy_na.data(), p_.dz_na.data(), p_.dx_nl.data(), p_.dy_nl.data(),
                      p_.dz_nl.data(), p_.ix.data(),    p_.iy.data(),    p_.iz.data(),    packed_.data()};
  const double inv_m = 1.0 / p_.mass;
  const double kick = 0.5 * dt / p_.mass;  // the kernel's closing kick factor (kick_dt / M)
  const std::size_t nvec = n / L::W;
  double max_disp2 = 0.0, max_step2 = 0.0;
  const std::size_t nblocks = forceBlocks(n);
  constexpr std::size_t kBlockVectors = kForceBlockParticles / L::W;
#pragma omp parallel reduction(max : max_disp2, max_step2)
  {
    L::V local = L::zero(), local_step = L::zero();
    // The same blocks as the force kernel's share of this thread (work_split.hpp).
    const int thread = omp_get_thread_num();
    const double start = omp_get_wtime();
    const auto [first_block, end_block] = WorkSplit::mine(&split_, nblocks);
    const std::size_t c_end = std::min(nvec, end_block * kBlockVectors);
    for (std::size_t c = std::min(nvec, first_block * kBlockVectors); c < c_end; ++c)
      driftLanes<L, Sllod, KickPending, WritePositions>(a, c * L::W, box_, dt, inv_m, kick, local, local_step);
    split_.addTime(thread, omp_get_wtime() - start);
    max_disp2 = std::max(max_disp2, L::maxLane(local));
    max_step2 = std::max(max_step2, L::maxLane(local_step));
  }
  if (const std::size_t first = nvec * L::W; first < n) {
    // The last, partial vector through the same vector code, in copies padded with the last particle: a
    // particle's bits must not depend on whether it sits in the partial vector (it does in one process and
    // not on a rank of a decomposition), and scalar code may contract a·b + c into fused operations
    // differently from vector code.
    struct Tail {
      alignas(64) double v[15][L::W];  // the arrays of DriftArrays, in its order; 6..8 are the forces
      alignas(64) std::int32_t im[3][L::W];
      KernelParticle packed[L::W];
    } t;
    double* const state[12] = {a.x, a.y, a.z, a.vx, a.vy, a.vz, a.nax, a.nay, a.naz, a.nlx, a.nly, a.nlz};
    const double* const forces[3] = {a.fx, a.fy, a.fz};
    std::int32_t* const images[3] = {a.imx, a.imy, a.imz};
    auto slot = [](int k) { return k < 6 ? k : k + 3; };  // state array k in t.v
    for (unsigned l = 0; l < L::W; ++l) {
      const std::size_t i = std::min(first + l, n - 1);
      for (int k = 0; k < 12; ++k) t.v[slot(k)][l] = state[k][i];
      for (int k = 0; k < 3; ++k) t.v[6 + k][l] = forces[k][i], t.im[k][l] = images[k][i];
      t.packed[l] = a.packed[i];
    }
    const DriftArrays ta{t.v[0],  t.v[1],  t.v[2],  t.v[3],  t.v[4],  t.v[5],  t.v[6],  t.v[7],    t.v[8],    t.v[9],
                         t.v[10], t.v[11], t.v[12], t.v[13], t.v[14], t.im[0], t.im[1], t.im[2], t.packed};
    L::V local = L::zero(), local_step = L::zero();
    driftLanes<L, Sllod, KickPending, WritePositions>(ta, 0, box_, dt, inv_m, kick, local, local_step);
    for (std::size_t i = first; i < n; ++i) {
      const std::size_t l = i - first;
      for (int k = 0; k < 12; ++k) state[k][i] = t.v[slot(k)][l];
      for (int k = 0; k < 3; ++k) images[k][i] = t.im[k][l];
      a.packed[i] = t.packed[l];
    }
    max_disp2 = std::max(max_disp2, L::maxLane(local));  // padded lanes repeat a real particle's values
    max_step2 = std::max(max_step2, L::maxLane(local_step));
  }
  return {max_disp2, max_step2};
}

void System::partitionNear() { list_.partitionNear(packed_.data(), box_, &split_); }

void System::closingSllodKick(double half_dt) {
  // The kernel's fused kick added (dt/2) F_x/M; SLLOD adds the coupling (dt/2)(−γ̇ c_y(t+dt)), and vy already
  // holds c_y(t+dt) after that kick.
  const std::size_t n = p_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) p_.vx[i] += half_dt * box_.sllodAccelerationX(p_.vy[i]);
}

void System::requireSettled() const {
  if (!settled())
    throw std::logic_error("jamflow internal error: the state was read after an unobserved step "
                           "(step(measure, observed = false) without settle())");
}

void System::copyPositionsFromPacked() {
  const std::size_t n = p_.size();
  const KernelParticle* __restrict in = packed_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] = in[i].x;
    p_.y[i] = in[i].y;
    p_.z[i] = in[i].z;
  }
  positions_in_packed_ = false;
}

System::Reader System::reader() const {
  Reader r;
  r.p_ = &p_;
  r.packed_ = packed_.data();
  r.kick_ = 0.5 * dt_ / p_.mass;
  r.box_ = &box_;
  r.kick_pending_ = kick_pending_;
  r.positions_in_packed_ = positions_in_packed_;
  r.peculiar_ = sllod_;
  return r;
}

void System::settle() {
  if (positions_in_packed_) copyPositionsFromPacked();
  if (!kick_pending_) return;
  // The kernel's fused kick, as a pass of its own: the same expression (Reader::settledVelocity), the same bits.
  const Reader r = reader();
  const std::size_t n = p_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p_.vx[i] = r.settledVelocity(p_.vx[i], p_.fx[i]);
    p_.vy[i] = r.settledVelocity(p_.vy[i], p_.fy[i]);
    p_.vz[i] = r.settledVelocity(p_.vz[i], p_.fz[i]);
  }
  kick_pending_ = false;
}

ContactMeasures System::step(bool measure, bool observed) {
  const double half = 0.5 * dt_;
  split_.fit(forceBlocks(p_.size()), omp_get_max_threads());
  box_.advance(dt_);
  if (packed_stale_) packState(0.0);  // the drift reads the positions from the records
  // SLLOD keeps the state settled after every step (its closing kick has the coupling term too).
  const bool write_positions = observed || sllod_;
  DriftMaxima moved;
  if (sllod_)
    moved = drift<true, false, true>(dt_);
  else if (kick_pending_)
    moved = write_positions ? drift<false, true, true>(dt_) : drift<false, true, false>(dt_);
  else
    moved = write_positions ? drift<false, false, true>(dt_) : drift<false, false, false>(dt_);
  kick_pending_ = false;
  positions_in_packed_ = !write_positions;
  if (domain_ != nullptr) {  // the schedules are the whole system's (ghosts hold their owners' values)
    double maxima[2] = {moved.since_build_sq, moved.step_sq};
    domain_->maxOverRanks(maxima, 2);
    moved = {maxima[0], maxima[1]};
  }
  list_.addTravel(std::sqrt(moved.step_sq));
  if (list_.needsRebuild(moved.since_build_sq, box_)) {
    if (positions_in_packed_) copyPositionsFromPacked();  // the build sorts the arrays
    rebuildList();
    packState(half);
    split_.fit(forceBlocks(p_.size()), omp_get_max_threads());  // a rank's particle count changes at builds
  }
  if (list_.needsNearPartition(box_)) partitionNear();  // packed_ holds the positions at t + dt
  const bool kick_now = write_positions;
  const ContactMeasures m =
      computeForcesPacked(packed_, p_, list_, box_, law_, measure, kick_now ? half : 0.0, &split_);
  kick_pending_ = !kick_now;
  split_.rebalance();
  if (domain_ != nullptr) domain_->refreshGhosts(p_, kick_now);
  if (sllod_) closingSllodKick(half);
  ++step_;
  return m;
}

void System::checkHealth(double max_overlap) const {
  requireSettled();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double vals[] = {p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.vy[i], p_.vz[i], p_.fx[i], p_.fy[i], p_.fz[i]};
    for (double v : vals) {
      if (!std::isfinite(v)) {
        throw NumericalError(fmt::format(
            "non-finite state at step {}: particle {} has position ({:.6g}, {:.6g}, {:.6g}), velocity ({:.6g}, "
            "{:.6g}, {:.6g}), force ({:.6g}, {:.6g}, {:.6g}); likely cause: run.dt = {} too large",
            step_, p_.id[i], p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.vy[i], p_.vz[i], p_.fx[i], p_.fy[i], p_.fz[i],
            dt_));
      }
    }
  }
  // A healthy dense packing has overlaps of a few percent of a diameter; half a diameter means collapse.
  if (max_overlap > p_.maxRadius())
    throw NumericalError(fmt::format("overlap {:.4g} exceeds half a diameter at step {}; likely cause: run.dt = {} "
                                     "too large or shear.rate too high for contact.k",
                                     max_overlap, step_, dt_));
  // A particle that would cross a quarter of a diameter per step (in the fluctuation frame) is blowing up.
  const double v_limit = 0.25 * 2.0 * p_.maxRadius() / dt_;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double v2 = fluctuationVx(i) * fluctuationVx(i) + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    if (v2 > v_limit * v_limit)
      throw NumericalError(fmt::format("particle {} has fluctuation speed {:.4g} > {:.3g} (a quarter diameter per "
                                       "step) at step {}; likely cause: run.dt = {} too large or shear.rate too high",
                                       p_.id[i], std::sqrt(v2), v_limit, step_, dt_));
  }
}

}  // namespace jamflow
