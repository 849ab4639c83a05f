// Slab pictures and a minimal PNG encoder (see picture.hpp).
#include "jamflow/analysis/picture.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace jamflow::analysis {

Slab extractSlab(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                 const std::vector<double>& radius, const std::vector<double>& m, double box_length,
                 double half_thickness) {
  Slab s;
  s.box_length = box_length;
  const double zc = 0.5 * box_length;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::abs(z[i] - zc) >= half_thickness) continue;
    s.x.push_back(x[i]);
    s.y.push_back(y[i]);
    s.z.push_back(z[i]);
    s.radius.push_back(radius[i]);
    s.m.push_back(m[i]);
  }
  return s;
}

namespace {

void putU32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xFF));
}

void chunk(std::string& out, const char* type, const std::string& data) {
  putU32(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  const auto crc = crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()));
  putU32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

std::string encodePng(int width, int height, const std::vector<std::uint8_t>& rgb) {
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<std::size_t>(width) * height * 3)
    throw std::invalid_argument("encodePng: image size does not match the pixel buffer");
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  putU32(ihdr, static_cast<std::uint32_t>(width));
  putU32(ihdr, static_cast<std::uint32_t>(height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, no filter method, no interlace
  chunk(out, "IHDR", ihdr);
  // Scanlines, each with filter byte 0 (none).
  const std::size_t row = static_cast<std::size_t>(width) * 3;
  std::vector<std::uint8_t> raw((row + 1) * static_cast<std::size_t>(height));
  for (int r = 0; r < height; ++r) {
    raw[r * (row + 1)] = 0;
    std::copy_n(rgb.begin() + static_cast<std::ptrdiff_t>(r * row), row, raw.begin() + static_cast<std::ptrdiff_t>(r * (row + 1) + 1));
  }
  uLongf zlen = compressBound(static_cast<uLong>(raw.size()));
  std::string z(zlen, '\0');
  if (compress2(reinterpret_cast<Bytef*>(z.data()), &zlen, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("encodePng: zlib compression failed");
  z.resize(zlen);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", "");
  return out;
}

std::string renderSlabPng(const Slab& slab, double pixels_per_diameter) {
  const double L = slab.box_length;
  if (!(L > 0)) throw std::invalid_argument("renderSlabPng: empty slab");
  const double scale = std::max(pixels_per_diameter, 400.0 / L);  // pixels per unit length (d = 1)
  const int size = static_cast<int>(std::ceil(L * scale));
  std::vector<std::uint8_t> img(static_cast<std::size_t>(size) * size * 3, 0);
  for (std::size_t p = 0; p < img.size(); p += 3) {  // background
    img[p] = 12;
    img[p + 1] = 12;
    img[p + 2] = 16;
  }
  std::vector<std::size_t> order(slab.x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return slab.z[a] < slab.z[b]; });
  const double threshold = std::exp(-1.0);
  for (std::size_t k : order) {
    const bool fast = slab.m[k] < threshold;
    const double base[3] = {fast ? 255.0 : 70.0, fast ? 225.0 : 80.0, fast ? 120.0 : 120.0};
    const double cx = slab.x[k] * scale, cy = (L - slab.y[k]) * scale, rr = slab.radius[k] * scale;
    const int x0 = std::max(0, static_cast<int>(std::floor(cx - rr))), x1 = std::min(size - 1, static_cast<int>(std::ceil(cx + rr)));
    const int y0 = std::max(0, static_cast<int>(std::floor(cy - rr))), y1 = std::min(size - 1, static_cast<int>(std::ceil(cy + rr)));
    for (int py = y0; py <= y1; ++py)
      for (int px = x0; px <= x1; ++px) {
        const double dx = px + 0.5 - cx, dy = py + 0.5 - cy, q = (dx * dx + dy * dy) / (rr * rr);
        if (q >= 1.0) continue;
        const double shade = 0.45 + 0.55 * std::sqrt(1.0 - q);  // a sphere lit from the viewer
        std::uint8_t* px3 = &img[(static_cast<std::size_t>(py) * size + px) * 3];
        for (int c = 0; c < 3; ++c) px3[c] = static_cast<std::uint8_t>(std::min(255.0, base[c] * shade));
      }
  }
  return encodePng(size, size, img);
}

}  // namespace jamflow::analysis
