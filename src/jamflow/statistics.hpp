// Statistics: mean and standard error of a correlated time series by block averaging
// (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)): the series is halved repeatedly by pairwise
// averaging; at each level the naive standard error σ/√(n_b − 1) is computed; the reported error is the
// largest over the levels that keep at least 8 blocks (a conservative plateau estimate).
#pragma once

#include <vector>

namespace jamflow {

struct MeanError {
  double mean = 0.0;
  double err = 0.0;
};

MeanError blockAverage(const std::vector<double>& series);

}  // namespace jamflow
