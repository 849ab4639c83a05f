// Snapshot pictures in the style of Hatano's Fig. 2: a slab |z − L/2| < half_thickness of the box seen along
// −z (x to the right = flow, y up = gradient), each grain a shaded disc of its radius, grains with
// m_i < e^{-1} (the fast ones) bright, the others dark; nearer grains (larger z) drawn over farther ones.
// PNG (8-bit RGB) is encoded here with zlib's compress2/crc32 (zlib is linked through HDF5's libraries).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace jamflow::analysis {

struct Slab {
  std::int64_t step = -1;  // -1: empty
  double time = 0.0, box_length = 0.0, offset = 0.0;
  std::vector<double> x, y, z, radius, m;
  bool empty() const { return step < 0; }
};

// Grains of a configuration within the slab (positions wrapped into [0, L)).
Slab extractSlab(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                 const std::vector<double>& radius, const std::vector<double>& m, double box_length,
                 double half_thickness = 1.5);

// Encode an 8-bit RGB image (rgb: width·height·3 bytes, rows top to bottom) as PNG bytes.
std::string encodePng(int width, int height, const std::vector<std::uint8_t>& rgb);

// Render the slab; `pixels_per_diameter` sets the scale (the image is at least 400 pixels wide).
std::string renderSlabPng(const Slab& slab, double pixels_per_diameter = 12.0);

}  // namespace jamflow::analysis
