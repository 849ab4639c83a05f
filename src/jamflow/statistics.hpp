// Statistics: mean and standard error of a correlated time series by block averaging
// (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)): the series is halved repeatedly by pairwise
// averaging; at each level the naive standard error σ/√(n_b − 1) is computed; the reported error is the
// largest over the levels that keep at least 8 blocks (a conservative plateau estimate).
//
// Special cases (an error that cannot be estimated is NaN, written as JSON null, never 0):
//   empty series           mean = NaN, err = NaN
//   one value              mean = that value, err = NaN (one block carries no information on the spread)
//   2..7 values            err = naive σ/√(n − 1) (no blocking level has 8 blocks)
//   all values equal       mean = that value exactly, err = 0 exactly (zero variance is a legitimate result)
//   non-finite mean        err = NaN (also for a constant ±inf series)
//
// Calibration (tests/unit/test_statistics.cpp): AR(1) series x_t = a x_{t−1} + σ e_t, stationary start,
// n = 2^14, 400 realisations each, against the exact Var(mean) = (σ_x²/n)[1 + 2 Σ_{k<n} (1 − k/n) a^k]:
// fraction with |mean| ≤ err (1σ coverage, ideal 0.683) 0.74 / 0.75 / 0.73 / 0.66 and median err / exact
// 1.09 / 1.09 / 1.08 / 1.00 for a = 0 / 0.5 / 0.9 / 0.99 (integrated correlation time τ = (1 + a)/(1 − a) =
// 1 / 3 / 19 / 199 samples); four other seed sets give 0.67–0.76. Taking the max over levels makes the error ≈ 10 %
// conservative when the correlation is short.
// Limitation: the levels with ≥ 8 blocks must reach block sizes ≫ τ, i.e. the series must span ≳ 100 τ.
// Shorter series give errors that are too small, and this is not detected: for a = 0.99 (τ = 199), n = 4096
// gives coverage ≈ 0.55–0.61 (median err 0.86 × exact) and n = 1024 gives ≈ 0.50 (0.58 × exact).
// (An automated χ²-based choice of level, Jonsson, PRE 98, 043304 (2018), was tried on the same test and does
// worse here: coverage 0.57–0.60 and median err 0.79 × exact at a = 0.99, n = 2^14; so the max is kept.)
#pragma once

#include <limits>
#include <vector>

namespace jamflow {

struct MeanError {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double err = std::numeric_limits<double>::quiet_NaN();  // NaN: no error can be estimated
};

MeanError blockAverage(const std::vector<double>& series);

}  // namespace jamflow
