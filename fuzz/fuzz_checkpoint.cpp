// libFuzzer target: the checkpoint reader (jamflow::deserializeCheckpoint and jamflow::checkpointConfig).
// Built and run by fuzz/run-fuzzers. Every input may be refused with jamflow::InputError; anything else escaping
// (std::length_error, std::bad_alloc ...), a crash or a sanitizer report is a finding.
//
// The first input byte (mod 4) picks how the rest becomes a checkpoint file:
//   0  the bytes as they are (header checks: magic, version, size, CRC);
//   1  the bytes as the payload, behind a correct header (size and CRC-32 made to match), so the payload parser
//      itself is reached;
//   2  patches applied to the payload of a real checkpoint of a small system (N = 80) made at start-up, then
//      re-sealed: records of 5 bytes (u32 offset, u8 value) set one byte each; a record whose offset has the top
//      bit set truncates the payload there instead. This keeps inputs close to valid files, so lengths, counts
//      and indices deep in the payload get exercised;
//   3  the integer fields of that real payload (every array length, the config length, the neighbour stride, the
//      step, frame and thermo byte counts) changed, then re-sealed: records of 9 bytes (u8 selector, u64 value);
//      selector % fields picks the field, selector / 64 the change: 0 set to value, 1 add value, 2 xor
//      value << 56 into the high byte (a corrupted high byte), 3 set to all ones.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "jamflow/checkpoint.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/particles.hpp"
#include "jamflow/system.hpp"

namespace {

constexpr std::size_t kHeader = 28;  // "JAMFLOWC" | u32 version | u32 reserved | u64 payload bytes | u32 CRC-32

jamflow::Config smallConfig() {
  jamflow::Config cfg;
  cfg.n = 80;
  cfg.rate = 0.1;
  cfg.validate();
  return cfg;
}

std::string seal(const std::string& payload) {
  std::string out(kHeader, '\0');
  std::memcpy(out.data(), "JAMFLOWC", 8);
  const std::uint32_t version = jamflow::kCheckpointVersion, reserved = 0;
  const std::uint64_t size = payload.size();
  const std::uint32_t crc = jamflow::crc32(payload.data(), payload.size());
  std::memcpy(out.data() + 8, &version, 4);
  std::memcpy(out.data() + 12, &reserved, 4);
  std::memcpy(out.data() + 16, &size, 8);
  std::memcpy(out.data() + 24, &crc, 4);
  return out + payload;
}

struct Field {
  std::size_t offset;
  std::size_t width;  // bytes (4 or 8)
};

// Offsets of the integer fields of a payload, walking the layout of serializeCheckpoint. Empty if the walk does
// not end exactly at the end of the payload (the format changed: mode 3 is then off, with a message).
std::vector<Field> integerFields(const std::string& payload) {
  std::vector<Field> out;
  std::size_t pos = 0;
  bool ok = true;
  auto u64 = [&](std::size_t at) {
    std::uint64_t v = 0;
    if (at + 8 <= payload.size()) std::memcpy(&v, payload.data() + at, 8);
    else ok = false;
    return v;
  };
  auto length = [&](std::size_t elem) {  // a u64 length followed by that many elements
    const std::uint64_t n = u64(pos);
    out.push_back({pos, 8});
    pos += 8;
    if (n > payload.size()) ok = false;
    else pos += static_cast<std::size_t>(n) * elem;
  };
  jamflow::Particles probe;
  length(1);                    // config TOML
  out.push_back({pos, 8});      // step
  pos += 16;                    // step, box strain
  for (std::size_t k = 0; k < probe.realArrays().size(); ++k) length(8);
  for (std::size_t k = 0; k < probe.intArrays().size(); ++k) length(4);
  length(8);                    // id
  out.push_back({pos, 4});      // neighbour stride
  pos += 4 + 8;                 // stride, build strain
  out.push_back({pos, 8});      // builds
  pos += 8;
  length(4);                    // neighbour counts
  length(4);                    // neighbour indices
  pos += 8;                     // start strain
  length(8);                    // samples
  pos += 8 * jamflow::kLayers + 8;  // layer sums, layer samples
  out.push_back({pos, 8});      // thermo bytes
  out.push_back({pos + 8, 8});  // frames
  pos += 24;                    // thermo bytes, frames, wall seconds
  length(8);                    // analysis
  if (!ok || pos != payload.size()) {
    std::fprintf(stderr, "fuzz_checkpoint: payload layout walk ended at %zu of %zu bytes: mode 3 disabled\n", pos,
                 payload.size());
    out.clear();
  }
  return out;
}

struct Pristine {
  jamflow::Config cfg = smallConfig();
  std::string payload;
  std::vector<Field> fields;
  Pristine() {
    jamflow::System sys(cfg);
    sys.initialiseRandom(7, true);
    jamflow::RunState run;
    run.config_toml = cfg.toToml();
    for (int s = 0; s < 3 * jamflow::ThermoSample::kFields; ++s) run.samples.push_back(0.25 * s);
    run.layer_samples = 3;
    run.thermo_bytes = 1234;
    run.frames = 2;
    run.analysis = {1.0, 2.0, 3.0, 4.0};
    const std::string file = jamflow::serializeCheckpoint(sys, run);
    payload = file.substr(kHeader);
    // The unmodified checkpoint must load: otherwise mode 2 would only test refusals.
    jamflow::System again(cfg);
    jamflow::RunState r;
    try {
      jamflow::deserializeCheckpoint(file, "pristine", again, r);
    } catch (const jamflow::InputError& e) {
      std::fprintf(stderr, "fuzz_checkpoint: the pristine checkpoint does not load: %s\n", e.what());
      std::abort();
    }
    fields = integerFields(payload);
  }
};

const Pristine& pristine() {
  static const Pristine p;
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  pristine();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Pristine& p = pristine();
  const std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  std::string bytes;
  switch (data[0] % 4) {
    case 0: bytes = body; break;
    case 1: bytes = seal(body); break;
    case 3: {
      if (p.fields.empty()) return 0;
      std::string payload = p.payload;
      for (std::size_t k = 0; k + 9 <= body.size(); k += 9) {
        const auto sel = static_cast<std::uint8_t>(body[k]);
        std::uint64_t value;
        std::memcpy(&value, body.data() + k + 1, 8);
        const Field& f = p.fields[sel % p.fields.size()];
        std::uint64_t cur = 0;
        std::memcpy(&cur, payload.data() + f.offset, f.width);
        switch (sel / 64) {
          case 0: cur = value; break;
          case 1: cur += value; break;
          case 2: cur ^= (value & 0xFF) << (8 * f.width - 8); break;
          default: cur = ~std::uint64_t{0};
        }
        std::memcpy(payload.data() + f.offset, &cur, f.width);
      }
      bytes = seal(payload);
      break;
    }
    default: {
      std::string payload = p.payload;
      for (std::size_t k = 0; k + 5 <= body.size() && !payload.empty(); k += 5) {
        std::uint32_t off;
        std::memcpy(&off, body.data() + k, 4);
        const std::size_t at = (off & 0x7FFFFFFFu) % payload.size();
        if (off & 0x80000000u)
          payload.resize(at);
        else
          payload[at] = body[k + 4];
      }
      bytes = seal(payload);
    }
  }
  try {
    (void)jamflow::checkpointConfig(bytes, "fuzz.bin");
  } catch (const jamflow::InputError&) {
  }
  // FUZZ_TOLERATE_STD_EXCEPTIONS=1 keeps searching past a known finding of the "other exception" kind (memory
  // errors and crashes still stop the run).
  static const bool tolerate = std::getenv("FUZZ_TOLERATE_STD_EXCEPTIONS") != nullptr;
  try {
    jamflow::System sys(p.cfg);
    jamflow::RunState run;
    jamflow::deserializeCheckpoint(bytes, "fuzz.bin", sys, run);
  } catch (const jamflow::InputError&) {
  } catch (const std::exception&) {
    if (!tolerate) throw;
  }
  return 0;
}
