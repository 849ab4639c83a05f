// Block averaging (see statistics.hpp).
#include "jamflow/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace jamflow {

MeanError blockAverage(const std::vector<double>& series) {
  MeanError out;  // mean and err NaN
  if (series.empty()) return out;
  const double first = series.front();
  if (std::all_of(series.begin(), series.end(), [first](double v) { return v == first; })) {
    out.mean = first;
    if (series.size() >= 2 && std::isfinite(first)) out.err = 0.0;  // zero variance: a legitimate zero error
    return out;
  }
  // Here series.size() >= 2 (a single value is constant).
  double mean = 0.0;
  for (double v : series) mean += v;
  mean /= static_cast<double>(series.size());
  out.mean = mean;
  if (!std::isfinite(mean)) return out;
  std::vector<double> blocks = series;
  double best = 0.0;
  while (blocks.size() >= 8) {
    const double nb = static_cast<double>(blocks.size());
    double var = 0.0;
    for (double v : blocks) var += (v - mean) * (v - mean);
    var /= nb;
    best = std::max(best, std::sqrt(var / (nb - 1.0)));
    std::vector<double> next(blocks.size() / 2);
    for (std::size_t k = 0; k < next.size(); ++k) next[k] = 0.5 * (blocks[2 * k] + blocks[2 * k + 1]);
    blocks.swap(next);
  }
  if (best == 0.0) {  // fewer than 8 values (or every level rounded to zero variance): the naive error
    double var = 0.0;
    for (double v : series) var += (v - mean) * (v - mean);
    best = std::sqrt(var / static_cast<double>(series.size()) / static_cast<double>(series.size() - 1));
  }
  out.err = best;
  return out;
}

}  // namespace jamflow
