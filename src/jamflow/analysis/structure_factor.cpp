// S_m(k) and its Ornstein–Zernike fit (see structure_factor.hpp).
#include "jamflow/analysis/structure_factor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>

#include "jamflow/analysis/dynamics.hpp"
#include "jamflow/optimize.hpp"

namespace jamflow::analysis {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::vector<WaveVector> shellVectors(const LeesEdwardsBox& box, const StructureFactorOptions& opt) {
  const double L = box.length(), dk = 2 * kPi / L, t = box.tilt();
  const auto shells = static_cast<std::size_t>(std::floor(opt.k_max / dk + 0.5));
  const int nmax = static_cast<int>(std::ceil(opt.k_max / dk)) + 1;
  std::vector<std::vector<WaveVector>> by_shell(shells);
  for (int n1 = 0; n1 <= nmax; ++n1)
    for (int n2 = -2 * nmax; n2 <= 2 * nmax; ++n2)
      for (int n3 = -nmax; n3 <= nmax; ++n3) {
        if (n1 == 0 && (n2 < 0 || (n2 == 0 && n3 <= 0))) continue;  // one of ±k, and not k = 0
        const double kx = dk * n1, ky = dk * (n2 - n1 * t), kz = dk * n3;
        const double k = std::sqrt(kx * kx + ky * ky + kz * kz);
        const auto j = static_cast<std::size_t>(std::floor(k / dk + 0.5));
        if (j < 1 || j > shells || k > opt.k_max) continue;
        by_shell[j - 1].push_back({n1, n2, n3, kx, ky, kz, j - 1});
      }
  std::vector<WaveVector> out;
  for (auto& s : by_shell) {
    const std::size_t stride = std::max<std::size_t>(1, (s.size() + opt.max_vectors - 1) / opt.max_vectors);
    for (std::size_t i = 0; i < s.size(); i += stride) out.push_back(s[i]);
  }
  return out;
}

ShellSums fieldStructureFactor(const std::vector<double>& x, const std::vector<double>& y,
                               const std::vector<double>& z, const std::vector<double>& w,
                               const LeesEdwardsBox& box, const StructureFactorOptions& opt) {
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n || w.size() != n) throw std::invalid_argument("fieldStructureFactor: sizes");
  const double L = box.length(), t = box.tilt();
  const std::vector<WaveVector> kv = shellVectors(box, opt);
  int m1 = 0, m2 = 0, m3 = 0;
  for (const auto& v : kv) {
    m1 = std::max(m1, v.n1);
    m2 = std::max(m2, std::abs(v.n2));
    m3 = std::max(m3, std::abs(v.n3));
  }
  const std::size_t nv = kv.size();
  // Fixed chunks of particles, each summed on its own and then added in chunk order: the same bits for any
  // thread count.
  constexpr std::size_t kChunk = 2048;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::complex<double>> partial(chunks * nv), partial_rho(chunks * nv);
#pragma omp parallel
  {
    std::vector<std::complex<double>> e1(m1 + 1), e2(2 * m2 + 1), e3(2 * m3 + 1);
    auto powers = [](std::complex<double>* out, int lo, int hi, double phase) {
      const std::complex<double> b(std::cos(phase), std::sin(phase));
      std::complex<double> p(1.0, 0.0);
      out[-lo] = p;
      for (int k = 1; k <= hi; ++k) out[-lo + k] = (p *= b);
      p = 1.0;
      const std::complex<double> bc = std::conj(b);
      for (int k = 1; k <= -lo; ++k) out[-lo - k] = (p *= bc);
    };
#pragma omp for schedule(static)
    for (std::size_t c = 0; c < chunks; ++c) {
      std::complex<double>* acc = partial.data() + c * nv;
      std::complex<double>* acc_rho = partial_rho.data() + c * nv;
      for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
        // k·r = (2π/L) [n1 (x − t y) + n2 y + n3 z]
        powers(e1.data(), 0, m1, 2 * kPi * (x[i] - t * y[i]) / L);
        powers(e2.data(), -m2, m2, 2 * kPi * y[i] / L);
        powers(e3.data(), -m3, m3, 2 * kPi * z[i] / L);
        const double wi = w[i];
        for (std::size_t v = 0; v < nv; ++v) {
          const auto& q = kv[v];
          const std::complex<double> e = e1[q.n1] * e2[q.n2 + m2] * e3[q.n3 + m3];
          acc[v] += wi * e;
          acc_rho[v] += e;
        }
      }
    }
  }
  ShellSums out;
  out.dk = 2 * kPi / L;
  out.particles = n;
  const std::size_t shells = static_cast<std::size_t>(std::floor(opt.k_max / out.dk + 0.5));
  out.s_sum.assign(shells, 0.0);
  out.k_sum.assign(shells, 0.0);
  out.vectors.assign(shells, 0.0);
  out.rho_sum.assign(shells, 0.0);
  for (std::size_t v = 0; v < nv; ++v) {
    std::complex<double> f = 0, fr = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      f += partial[c * nv + v];
      fr += partial_rho[c * nv + v];
    }
    const auto& q = kv[v];
    out.s_sum[q.shell] += std::norm(f) / static_cast<double>(n);
    out.rho_sum[q.shell] += std::norm(fr) / static_cast<double>(n);
    out.k_sum[q.shell] += std::sqrt(q.kx * q.kx + q.ky * q.ky + q.kz * q.kz);
    out.vectors[q.shell] += 1;
  }
  return out;
}

namespace {

// Weighted linear least squares of S = c + b B(k) + χ g(k), g = 1/(1 + k²ξ²) (b = 0 without a basis B; the
// accumulator passes B = k², so b is the d of the header); returns χ² and sets c, b, χ.
double ozLinear(const std::vector<double>& k, const std::vector<double>& S, const std::vector<double>& B,
                const std::vector<double>& wgt, std::size_t end, double xi, double& c, double& b, double& chi) {
  const bool with_basis = !B.empty();
  const int m = with_basis ? 3 : 2;
  double A[3][3] = {}, y[3] = {};
  for (std::size_t j = 0; j < end; ++j) {
    const double basis[3] = {1.0, 1.0 / (1.0 + k[j] * k[j] * xi * xi), with_basis ? B[j] : 0.0};
    for (int a = 0; a < m; ++a) {
      y[a] += wgt[j] * basis[a] * S[j];
      for (int d = 0; d < m; ++d) A[a][d] += wgt[j] * basis[a] * basis[d];
    }
  }
  // Gaussian elimination with partial pivoting (m ≤ 3).
  double x[3] = {};
  for (int col = 0; col < m; ++col) {
    int piv = col;
    for (int r = col + 1; r < m; ++r)
      if (std::fabs(A[r][col]) > std::fabs(A[piv][col])) piv = r;
    for (int d = 0; d < m; ++d) std::swap(A[col][d], A[piv][d]);
    std::swap(y[col], y[piv]);
    if (!(std::fabs(A[col][col]) > 1e-300)) return std::numeric_limits<double>::infinity();
    for (int r = col + 1; r < m; ++r) {
      const double f = A[r][col] / A[col][col];
      for (int d = col; d < m; ++d) A[r][d] -= f * A[col][d];
      y[r] -= f * y[col];
    }
  }
  for (int r = m - 1; r >= 0; --r) {
    double v = y[r];
    for (int d = r + 1; d < m; ++d) v -= A[r][d] * x[d];
    x[r] = v / A[r][r];
  }
  c = x[0];
  chi = x[1];
  b = with_basis ? x[2] : 0.0;
  double q = 0;
  for (std::size_t j = 0; j < end; ++j) {
    const double res = S[j] - c - b * (with_basis ? B[j] : 0.0) - chi / (1.0 + k[j] * k[j] * xi * xi);
    q += wgt[j] * res * res;
  }
  return q;
}

}  // namespace

OzFit fitOrnsteinZernike(const std::vector<double>& k, const std::vector<double>& S, const std::vector<double>& counts,
                         double k_max, const std::vector<double>& basis) {
  OzFit f;
  std::vector<double> kk, ss, nn, bb;
  for (std::size_t j = 0; j < k.size(); ++j)
    if (counts[j] > 0 && std::isfinite(S[j]) && std::isfinite(k[j])) {
      kk.push_back(k[j]);
      ss.push_back(S[j]);
      nn.push_back(counts[j]);
      if (!basis.empty()) bb.push_back(basis[j]);
    }
  if (kk.size() < 4) return f;
  const double xi_lo = 0.02, xi_hi = 4.0 / kk.front();  // up to k_min ξ = 4: the plateau must be in view
  double k_fit = k_max;
  for (int pass = 0; pass < 4; ++pass) {
    std::size_t end = 0;
    while (end < kk.size() && kk[end] <= k_fit * (1 + 1e-12)) ++end;
    if (end < 4) end = std::min<std::size_t>(4, kk.size());
    // Weights from a first unweighted-by-model pass (σ ∝ S_j), then from the fit itself.
    std::vector<double> wgt(end);
    for (std::size_t j = 0; j < end; ++j) wgt[j] = nn[j] / std::max(ss[j] * ss[j], 1e-300);
    double best_xi = xi_lo, c = 0, slope = 0, chi = 0;
    for (int it = 0; it < 2; ++it) {
      auto q = [&](double lx) { return ozLinear(kk, ss, bb, wgt, end, std::exp(lx), c, slope, chi); };
      const Minimum1D m = minimize1D(q, std::log(xi_lo), std::log(xi_hi), 201, 1e-9);
      best_xi = std::exp(m.x);
      q(std::log(best_xi));
      for (std::size_t j = 0; j < end; ++j) {
        const double model = c + slope * (bb.empty() ? 0.0 : bb[j]) + chi / (1.0 + kk[j] * kk[j] * best_xi * best_xi);
        wgt[j] = nn[j] / std::max(model * model, 1e-300);
      }
    }
    f.ok = true;
    f.xi = best_xi;
    f.chi = chi;
    f.background = c;
    f.background_slope = slope;
    f.k_fit = kk[end - 1];
    f.shells = end;
    const double next = std::min(k_max, std::max(kFitMin, kFitTimesXi / best_xi));
    if (std::fabs(next - k_fit) < 0.5 * (kk.size() > 1 ? kk[1] - kk[0] : 0.0)) break;
    k_fit = next;
  }
  return f;
}

void StructureFactorAccumulator::add(const ShellSums& s) {
  if (particles_.empty()) {
    dk_ = s.dk;
    shells_ = s.shells();
  } else if (s.shells() != shells_ || std::fabs(s.dk - dk_) > 1e-12 * dk_) {
    throw std::invalid_argument("StructureFactorAccumulator: snapshots with different shells");
  }
  snap_s_.insert(snap_s_.end(), s.s_sum.begin(), s.s_sum.end());
  snap_k_.insert(snap_k_.end(), s.k_sum.begin(), s.k_sum.end());
  snap_n_.insert(snap_n_.end(), s.vectors.begin(), s.vectors.end());
  snap_p_.insert(snap_p_.end(), s.rho_sum.begin(), s.rho_sum.end());
  particles_.push_back(static_cast<double>(s.particles));
}

std::size_t StructureFactorAccumulator::blocks() const { return jackknifeBlocks(snapshots()); }

void StructureFactorAccumulator::table(std::size_t leave_out, std::vector<double>& k, std::vector<double>& S,
                                       std::vector<double>& counts, std::vector<double>* S_pack) const {
  k.assign(shells_, 0.0);
  S.assign(shells_, 0.0);
  counts.assign(shells_, 0.0);
  if (S_pack) S_pack->assign(shells_, 0.0);
  for (std::size_t s = 0; s < snapshots(); ++s) {
    if (jackknifeBlockOf(s, snapshots()) == leave_out) continue;
    for (std::size_t j = 0; j < shells_; ++j) {
      S[j] += snap_s_[s * shells_ + j];
      k[j] += snap_k_[s * shells_ + j];
      counts[j] += snap_n_[s * shells_ + j];
      if (S_pack) (*S_pack)[j] += snap_p_[s * shells_ + j];
    }
  }
  for (std::size_t j = 0; j < shells_; ++j) {
    if (S_pack) (*S_pack)[j] = counts[j] > 0 ? (*S_pack)[j] / counts[j] : kNaN;
    S[j] = counts[j] > 0 ? S[j] / counts[j] : kNaN;
    k[j] = counts[j] > 0 ? k[j] / counts[j] : kNaN;
  }
}

OzFit StructureFactorAccumulator::fit(std::size_t leave_out) const {
  std::vector<double> k, S, n;
  table(leave_out, k, S, n);
  std::vector<double> k2(k.size());
  for (std::size_t j = 0; j < k.size(); ++j) k2[j] = k[j] * k[j];
  return fitOrnsteinZernike(k, S, n, dk_ * (static_cast<double>(shells_) + 0.5), k2);
}

XiChi StructureFactorAccumulator::estimate() const {
  if (snapshots() == 0) return {kNaN, kNaN, kNaN, kNaN};
  const OzFit all = fit();
  std::vector<double> lx, lc;
  if (blocks() >= 2)
    for (std::size_t b = 0; b < blocks(); ++b) {
      const OzFit f = fit(b);
      lx.push_back(f.ok ? f.xi : kNaN);
      lc.push_back(f.ok ? f.chi : kNaN);
    }
  return {all.ok ? all.xi : kNaN, jackknifeError(lx), all.ok ? all.chi : kNaN, jackknifeError(lc)};
}

std::string StructureFactorAccumulator::csv() const {
  std::vector<double> k, S, n, Sp;
  table(SIZE_MAX, k, S, n, &Sp);
  std::string out = "k,S_m,vectors,S_err,S_pack\n";
  auto num = [](double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("nan"); };
  const double ns = static_cast<double>(snapshots());
  for (std::size_t j = 0; j < shells_; ++j) {
    double s1 = 0, s2 = 0;
    for (std::size_t s = 0; s < snapshots(); ++s) {
      const double c = snap_n_[s * shells_ + j];
      const double v = c > 0 ? snap_s_[s * shells_ + j] / c : 0.0;
      s1 += v;
      s2 += v * v;
    }
    const double err = standardErrorOfMean(s1, s2, ns);
    out += fmt::format("{},{},{},{},{}\n", num(k[j]), num(S[j]), num(ns > 0 ? n[j] / ns : kNaN), num(err), num(Sp[j]));
  }
  return out;
}

void StructureFactorAccumulator::save(StateWriter& w) const {
  w.num(dk_);
  w.u64(shells_);
  w.vec(snap_s_);
  w.vec(snap_k_);
  w.vec(snap_n_);
  w.vec(snap_p_);
  w.vec(particles_);
}

void StructureFactorAccumulator::load(StateReader& r) {
  dk_ = r.num();
  shells_ = r.u64();
  r.vec(snap_s_);
  r.vec(snap_k_);
  r.vec(snap_n_);
  r.vec(snap_p_);
  r.vec(particles_);
  if (snap_s_.size() != shells_ * particles_.size() || snap_k_.size() != snap_s_.size() ||
      snap_n_.size() != snap_s_.size() || snap_p_.size() != snap_s_.size())
    StateReader::fail("S_m(k) arrays are inconsistent");
}

}  // namespace jamflow::analysis
