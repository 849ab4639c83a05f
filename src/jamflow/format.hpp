// Numbers in jamflow's text outputs, written once: %.{digits}g, or a marker where the value is not finite
// ("null" in JSON, "nan" in CSV). Summary files keep 12 significant digits, tables and analysis members 10.
//   jsonNumber(v[, digits]), jsonMeanErr(mean, err[, digits]) = {"mean": m, "err": e}, csvNumber(v[, digits])
#pragma once

#include <string>

namespace jamflow {

std::string formatNumber(double v, int digits, const char* not_finite);
inline std::string jsonNumber(double v, int digits = 12) { return formatNumber(v, digits, "null"); }
inline std::string csvNumber(double v, int digits = 10) { return formatNumber(v, digits, "nan"); }
std::string jsonMeanErr(double mean, double err, int digits = 12);

}  // namespace jamflow
