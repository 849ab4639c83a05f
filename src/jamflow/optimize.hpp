// Small derivative-free minimisers for the collapse problems (a handful of parameters, cheap objectives).
//   nelderMead   Nelder–Mead simplex (standard coefficients 1, 2, 0.5, 0.5), stops when the spread of the
//                simplex values falls below `ftol` (relative + absolute) or after `max_evals` evaluations.
//   minimize1D   coarse scan of [lo, hi] on `n_scan` points, then golden-section refinement around the best.
#pragma once

#include <functional>
#include <vector>

namespace jamflow {

struct Minimum {
  std::vector<double> x;
  double f = 0.0;
  int evaluations = 0;
};

using Objective = std::function<double(const std::vector<double>&)>;

Minimum nelderMead(const Objective& f, std::vector<double> x0, const std::vector<double>& step, int max_evals = 4000,
                   double ftol = 1e-10);

struct Minimum1D {
  double x = 0.0;
  double f = 0.0;
};

Minimum1D minimize1D(const std::function<double(double)>& f, double lo, double hi, int n_scan = 61,
                     double xtol = 1e-6);

}  // namespace jamflow
