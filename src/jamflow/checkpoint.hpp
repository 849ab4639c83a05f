// Checkpoint: the complete state needed to continue a run bit for bit.
// File layout (little endian):
//   magic "JAMFLOWC" | u32 format version | u32 reserved | u64 payload bytes | u32 CRC-32 of payload | payload
// Payload: config TOML, step, box strain, particle arrays (storage order), the neighbour list (its order fixes
// the force summation order), and the RunState (thermo samples, profile sums, file lengths, timings).
// Readers refuse: wrong magic, a newer version, a size mismatch (truncation), a CRC mismatch (corruption).
#pragma once

#include <array>
#include <functional>
#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/observables.hpp"
#include "jamflow/system.hpp"

namespace jamflow {

struct RunState {
  std::string config_toml;
  double start_strain = 0.0;            // box strain when this run started (runs may continue another's state)
  std::vector<double> samples;          // ThermoSample::kFields values per sample, in order
  std::array<double, kLayers> layer_sum{};  // Σ over measured samples of layer mean v_x
  double layer_samples = 0.0;
  std::uint64_t thermo_bytes = 0;       // length of thermo.csv at the checkpoint
  std::uint64_t frames = 0;             // trajectory frames written
  double wall_seconds = 0.0;
  std::vector<double> analysis;         // opaque state of on-the-fly analysis
  // Writing only: when set, the analysis block (stream_analysis_size values) is streamed from the live state
  // through this instead of being copied into `analysis` first (the same bytes).
  std::function<void(const std::function<void(const double*, std::size_t)>& sink)> stream_analysis;
  std::size_t stream_analysis_size = 0;
  bool thermo_without_order = false;    // thermo.csv was begun without the q6, layering columns (format ≤ 2)
};

// 1: first format; 2: adds the neighbour list's near prefix (counts, travel, strain at the partition);
// 3: thermo samples gain q6 and layering (20 values), and a flag for thermo.csv files begun without them.
constexpr std::uint32_t kCheckpointVersion = 3;

std::string serializeCheckpoint(System& sys, const RunState& run);
// Streams the checkpoint to `path` crash-safely (temporary file, fsync, rename) without an in-memory copy.
void writeCheckpointFile(const std::string& path, System& sys, const RunState& run);
// Restores into `sys` (constructed from the same config) and `run`. Throws InputError naming the problem.
void deserializeCheckpoint(const std::string& bytes, const std::string& path, System& sys, RunState& run);
// Reads only the config TOML stored in a checkpoint (validates the file fully).
std::string checkpointConfig(const std::string& bytes, const std::string& path);
// The same two for a file, streamed in chunks (never held in memory: peak memory at N = 1e6).
// checkpointFileConfig validates header, size and CRC; deserializeCheckpointFile reads the state straight
// into `sys` and checks the CRC at the end (on an error `sys` is left partly overwritten: discard it).
std::string checkpointFileConfig(const std::string& path);
void deserializeCheckpointFile(const std::string& path, System& sys, RunState& run);

}  // namespace jamflow
