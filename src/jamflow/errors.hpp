// Error types. InputError: bad configuration, arguments or files (reported as one line, exit code 2).
// NumericalError: the state blew up (NaN, huge overlap, neighbour overflow); reported with a diagnosis.
#pragma once

#include <stdexcept>
#include <string>

namespace jamflow {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace jamflow
