// Shared by the MPI tests: the processor grids to try for R ranks, and deterministic pseudo-random numbers that
// depend only on what they are asked about (the same on every rank, whatever it holds).
#pragma once

#include <cstdint>
#include <vector>

#include <mpi.h>

#include <cmath>

#include "jamflow/decomposition.hpp"
#include "jamflow/particles.hpp"

namespace jamflow::test {

// MPI_Init for the test's lifetime, with this rank and the world's size.
struct MpiSession {
  int rank = 0, size = 1;
  MpiSession(int& argc, char**& argv) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  ~MpiSession() { MPI_Finalize(); }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

// The grid chooseProcessorGrid picks for R, then every other factorisation px × py × pz = R that fits n cells.
inline std::vector<ProcessorGrid> gridsFor(int ranks, int n) {
  std::vector<ProcessorGrid> grids{chooseProcessorGrid(ranks, n)};
  for (int px = 1; px <= ranks; ++px)
    for (int py = 1; px * py <= ranks; ++py)
      if (ranks % (px * py) == 0) {
        const ProcessorGrid g{{px, py, ranks / (px * py)}};
        if (g.text() != grids.front().text() && g.dims[2] <= n && px <= n && py <= n) grids.push_back(g);
      }
  return grids;
}

// A number in [−1, 1) from a 64-bit seed (splitmix64's finaliser).
inline double hashedUniformPM(std::uint64_t seed) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return 2.0 * static_cast<double>(z >> 11) * 0x1.0p-53 - 1.0;
}

// Moves particle i by (dx, 0, dz) and wraps x and z into [0, L) (no y move: no Lees–Edwards wrap needed).
inline void moveXZ(Particles& p, std::size_t i, double dx, double dz, double L) {
  p.x[i] += dx;
  p.z[i] += dz;
  p.x[i] -= L * std::floor(p.x[i] / L);
  p.z[i] -= L * std::floor(p.z[i] / L);
}

}  // namespace jamflow::test
