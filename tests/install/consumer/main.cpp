// Uses the installed jamflow library: a Lees–Edwards box, a small sheared system stepped a few times, and the
// build report of the library copy that was loaded. Prints "jamflow consumer: ok ..." and exits 0 when the
// numbers make sense.
#include <cmath>
#include <cstdio>

#include "jamflow/box.hpp"
#include "jamflow/build_info.hpp"
#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

int main() {
  jamflow::LeesEdwardsBox box(10.0, 0.1);
  box.setStrain(0.25);  // offset Δ = γ L = 2.5

  jamflow::Config cfg;
  cfg.n = 200;
  cfg.rate = 0.1;
  cfg.validate();
  jamflow::System sys(cfg);
  sys.initialiseRandom(7, true);
  for (int s = 0; s < 20; ++s) sys.step(false);
  sys.settle();
  double ke = 0;
  for (std::size_t i = 0; i < sys.particles().size(); ++i) {
    const double v = sys.fluctuationVx(i);
    ke += 0.5 * v * v;
  }
  const bool ok = box.offset() == 2.5 && sys.stepCount() == 20 && sys.particles().size() == 200 && std::isfinite(ke);
  std::printf("jamflow consumer: %s: box offset %.3f, N = %zu after %lld steps, kinetic energy (x) %.6g\n",
              ok ? "ok" : "FAILED", box.offset(), sys.particles().size(), static_cast<long long>(sys.stepCount()), ke);
  std::printf("library: %s\n", jamflow::describeBuild().c_str());
  return ok ? 0 : 1;
}
