// pairsWithin (pairs.hpp): the neighbour list's candidates, filtered at the cutoff.
#include "jamflow/analysis/pairs.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "jamflow/neighbor_list.hpp"
#include "jamflow/particles.hpp"

namespace jamflow::analysis {

PairList pairsWithin(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                     const LeesEdwardsBox& box, double cutoff) {
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n) throw std::invalid_argument("pairsWithin: x, y and z differ in length");
  if (!(cutoff > 0.0)) throw std::invalid_argument("pairsWithin: the cutoff must be > 0");
  const double L = box.length();
  for (std::size_t k = 0; k < n; ++k)
    if (!(x[k] >= 0.0 && x[k] < L && y[k] >= 0.0 && y[k] < L && z[k] >= 0.0 && z[k] < L))
      throw std::invalid_argument("pairsWithin: positions must be wrapped into [0, L)");
  struct Found {
    std::size_t i, j;
    double dx, dy, dz, r;
  };
  std::vector<Found> found;
  auto consider = [&](std::size_t i, std::size_t j) {
    double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j], dvx = 0.0;
    box.minImage(dx, dy, dz, dvx);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (r < cutoff) found.push_back({i, j, dx, dy, dz, r});
  };
  if (L >= 3.0 * cutoff) {
    Particles p;
    p.resize(n);
    p.x = x;
    p.y = y;
    p.z = z;
    std::fill(p.radius.begin(), p.radius.end(), 0.5 * cutoff);
    NeighborList list(cutoff, 0.0);
    list.buildWithoutSorting(p, box);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = 0; k < list.count(i); ++k)
        if (const std::size_t j = list.neighbor(i, k); j > i) consider(i, j);
  } else {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) consider(i, j);
  }
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  PairList out;
  for (const Found& f : found) {
    out.i.push_back(f.i);
    out.j.push_back(f.j);
    out.dx.push_back(f.dx);
    out.dy.push_back(f.dy);
    out.dz.push_back(f.dz);
    out.r.push_back(f.r);
  }
  return out;
}

}  // namespace jamflow::analysis
