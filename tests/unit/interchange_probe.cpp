// jamflow_interchange_probe: imports a LAMMPS data file or a GSD frame exactly as `jamflow run --from FILE` does
// (readInterchangeFile, configForImport, loadInterchangeState), evaluates the engine's forces on it once and
// prints what the CLI tests compare with other programs (tests/cli/test_export.py), as one JSON object:
//   n, L, offset, rate, volume
//   forces    [[fx, fy, fz], ...] per particle in file order (LAMMPS: atom-id order)
//   elastic, dashpot, virial   (1/V) Σ_{i<j} r_ij,α F_ij,β [xx, yy, zz, xy, xz, yz]: spring part, dashpot part, sum
//   kinetic   (1/V) Σ_i M v_iα v_iβ with the fluctuation velocities v = ṙ − γ̇(y − L/2) e_x (no mean removed)
//   contacts  [[i, j, r], ...] every touching pair (0-based file order, i < j), r its minimum-image distance
// usage: jamflow_interchange_probe FILE [--rate R] [--frame K] [--law hooke|hertz]
// Exit 2 with one line on stderr for a file the import refuses.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/interchange.hpp"
#include "jamflow/system.hpp"

int main(int argc, char** argv) {
  using namespace jamflow;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE [--rate R] [--frame K] [--law hooke|hertz]\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  Config cfg;
  std::int64_t frame = -1;
  for (int a = 2; a + 1 < argc; a += 2) {
    const std::string opt = argv[a];
    if (opt == "--rate") cfg.rate = std::atof(argv[a + 1]);
    else if (opt == "--frame") frame = std::atoll(argv[a + 1]);
    else if (opt == "--law") cfg.contact_law = argv[a + 1];
    else {
      std::fprintf(stderr, "probe: unknown option %s\n", opt.c_str());
      return 2;
    }
  }
  try {
    InterchangeState s = readInterchangeFile(path, frame, cfg.rate);
    const Config c = configForImport(cfg, s, {}, path);
    System sys(c);
    loadInterchangeState(sys, s);
    const ContactMeasures m = sys.evaluateForces(true);
    const Particles& p = sys.particles();
    const LeesEdwardsBox& box = sys.box();
    const std::size_t n = p.size();
    const double V = box.volume();
    std::vector<double> f(3 * n), kin(6, 0.0);
    std::vector<double> x(3 * n), rad(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(p.id[k]);
      f[3 * i] = p.fx[k];
      f[3 * i + 1] = p.fy[k];
      f[3 * i + 2] = p.fz[k];
      x[3 * i] = p.x[k];
      x[3 * i + 1] = p.y[k];
      x[3 * i + 2] = p.z[k];
      rad[i] = p.radius[k];
      const double v[3] = {sys.fluctuationVx(k), p.vy[k], p.vz[k]};
      const int pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
      for (int q = 0; q < 6; ++q) kin[static_cast<std::size_t>(q)] += p.mass * v[pairs[q][0]] * v[pairs[q][1]] / V;
    }
    std::string out = fmt::format("{{\"n\": {}, \"L\": {:.17g}, \"offset\": {:.17g}, \"rate\": {:.17g}, \"volume\": {:.17g},\n",
                                  n, box.length(), box.offset(), box.shearRate(), V);
    auto tensor = [&](const char* name, auto get) {
      out += fmt::format("\"{}\": [", name);
      for (std::size_t q = 0; q < 6; ++q) out += fmt::format("{}{:.17g}", q ? ", " : "", get(q));
      out += "],\n";
    };
    tensor("elastic", [&](std::size_t q) { return m.elastic[q] / V; });
    tensor("dashpot", [&](std::size_t q) { return m.dashpot[q] / V; });
    tensor("virial", [&](std::size_t q) { return (m.elastic[q] + m.dashpot[q]) / V; });
    tensor("kinetic", [&](std::size_t q) { return kin[q]; });
    out += "\"forces\": [";
    for (std::size_t i = 0; i < n; ++i)
      out += fmt::format("{}[{:.17g}, {:.17g}, {:.17g}]", i ? ",\n" : "\n", f[3 * i], f[3 * i + 1], f[3 * i + 2]);
    out += "],\n\"contacts\": [";
    bool first = true;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
        box.minImage(dx, dy, dz);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (r < rad[i] + rad[j]) {
          out += fmt::format("{}[{}, {}, {:.17g}]", first ? "\n" : ",\n", i, j, r);
          first = false;
        }
      }
    out += "]}\n";
    std::fputs(out.c_str(), stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probe: %s\n", e.what());
    return 2;
  }
  return 0;
}
