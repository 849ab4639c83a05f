// Numbers in the text outputs (see format.hpp).
#include "jamflow/format.hpp"

#include <fmt/format.h>

#include <cmath>

namespace jamflow {

std::string formatNumber(double v, int digits, const char* not_finite) {
  return std::isfinite(v) ? fmt::format("{:.{}g}", v, digits) : std::string(not_finite);
}

std::string jsonMeanErr(double mean, double err, int digits) {
  return fmt::format("{{\"mean\": {}, \"err\": {}}}", jsonNumber(mean, digits), jsonNumber(err, digits));
}

}  // namespace jamflow
