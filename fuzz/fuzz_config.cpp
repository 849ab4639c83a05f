// libFuzzer target: the config parser (jamflow::parseConfig + Config::validate, and applyOverride).
// Built and run by fuzz/run-fuzzers. Any input may be rejected with jamflow::InputError; anything else escaping,
// a crash, a sanitizer report or a broken invariant below is a finding.
// Invariants checked on every accepted config:
//   * the resolved dump round-trips: parseConfig(cfg.toToml()) gives the same values (resume and --from rely on it);
//   * validate() accepts the re-parsed config too.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"

namespace {

void roundTrip(const jamflow::Config& cfg) {
  const std::string dump = cfg.toToml();
  jamflow::Config again;
  try {
    again = jamflow::parseConfig(dump, "roundtrip");
    again.validate();
  } catch (const jamflow::InputError& e) {
    std::fprintf(stderr, "finding: a validated config does not re-parse: %s\n--- dump ---\n%s\n", e.what(),
                 dump.c_str());
    std::abort();
  }
  // Compare values (not text: -0 and 0 print differently but are the same number).
  const std::string diff = again.firstPhysicsDifference(cfg);
  if (!diff.empty() || again.strain != cfg.strain || again.checkpoint_every != cfg.checkpoint_every ||
      again.snapshot_every != cfg.snapshot_every) {
    std::fprintf(stderr, "finding: toToml round trip changes %s\n--- first ---\n%s\n--- second ---\n%s\n",
                 diff.empty() ? "an output key" : diff.c_str(), dump.c_str(), again.toToml().c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // 1. The whole input as a TOML config file.
  try {
    const jamflow::Config cfg = jamflow::parseConfig(text, "fuzz.toml");
    cfg.validate();
    roundTrip(cfg);
  } catch (const jamflow::InputError&) {
  }
  // 2. Each of the first lines as a --set section.key=value override of the defaults.
  std::size_t start = 0;
  for (int line = 0; line < 8 && start <= text.size(); ++line) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string assignment = text.substr(start, end - start);
    start = end + 1;
    try {
      jamflow::Config cfg;
      jamflow::applyOverride(cfg, assignment);
      cfg.validate();
      roundTrip(cfg);
    } catch (const jamflow::InputError&) {
    }
  }
  return 0;
}
