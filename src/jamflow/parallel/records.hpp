// Records of doubles between all ranks, as the halo build and the migration send them.
//   A record is `width` doubles (integers travel as their bits: bitsAsDouble / doubleAsBits); rank q's
//   records are contiguous in the send buffer, in the order of q. exchangeRecords sends the counts
//   (MPI_Alltoall), then the records (MPI_Alltoallv), and fills recv_counts (records from each rank) and recv
//   (their records, rank by rank).
// A whole particle is a record of kParticleRecord doubles: its 16 real arrays, 3 image counts, id and key, as
// the migration, the ghosts of a halo build and the gather to rank 0 all send it.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "jamflow/particles.hpp"

namespace jamflow::parallel {

template <class T>
double bitsAsDouble(T v) {
  static_assert(sizeof(T) <= sizeof(double));
  double d = 0.0;
  std::memcpy(&d, &v, sizeof(T));
  return d;
}

template <class T>
T doubleAsBits(double d) {
  T v{};
  std::memcpy(&v, &d, sizeof(T));
  return v;
}

// displs[q] = scale × (counts[0] + … + counts[q − 1]).
inline void exclusiveScan(const std::vector<int>& counts, std::vector<int>& displs, int scale) {
  displs.assign(counts.size(), 0);
  for (std::size_t q = 1; q < counts.size(); ++q) displs[q] = displs[q - 1] + counts[q - 1] * scale;
}

inline std::vector<int> scaled(const std::vector<int>& counts, int scale) {
  std::vector<int> s(counts);
  for (int& c : s) c *= scale;
  return s;
}

inline void exchangeRecords(MPI_Comm comm, int width, const std::vector<double>& send, const std::vector<int>& send_counts,
                            std::vector<int>& recv_counts, std::vector<double>& recv) {
  recv_counts.assign(send_counts.size(), 0);
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm);
  std::vector<int> send_displs, recv_displs;
  exclusiveScan(send_counts, send_displs, width);
  exclusiveScan(recv_counts, recv_displs, width);
  const std::vector<int> send_doubles = scaled(send_counts, width), recv_doubles = scaled(recv_counts, width);
  recv.resize(recv_counts.empty() ? 0
                                  : static_cast<std::size_t>(recv_displs.back()) +
                                        static_cast<std::size_t>(recv_doubles.back()));
  MPI_Alltoallv(send.data(), send_doubles.data(), send_displs.data(), MPI_DOUBLE, recv.data(), recv_doubles.data(),
                recv_displs.data(), MPI_DOUBLE, comm);
}

// Every rank's `send`, concatenated in rank order, on rank 0 (empty elsewhere). Collective.
inline std::vector<double> gatherOnRoot(MPI_Comm comm, const std::vector<double>& send) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // MPI counts are int: a gather of more than 2^31 − 1 doubles (the whole state above ~1e8 particles) stops
  // with an error instead of wrapping around.
  constexpr auto kMost = static_cast<std::size_t>(std::numeric_limits<int>::max());
  if (send.size() > kMost) throw std::length_error("a gather to rank 0 exceeds 2^31 doubles (N too large)");
  const int send_doubles = static_cast<int>(send.size());
  std::vector<int> counts(static_cast<std::size_t>(size), 0), displs;
  MPI_Gather(&send_doubles, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  if (rank == 0) {
    std::size_t total = 0;
    for (int c : counts) total += static_cast<std::size_t>(c);
    if (total > kMost) throw std::length_error("a gather to rank 0 exceeds 2^31 doubles (N too large)");
  }
  exclusiveScan(counts, displs, 1);
  std::vector<double> recv;
  if (rank == 0) recv.resize(static_cast<std::size_t>(displs.back()) + static_cast<std::size_t>(counts.back()));
  MPI_Gatherv(send.data(), send_doubles, MPI_DOUBLE, recv.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, comm);
  return recv;
}

inline constexpr std::size_t kParticleReals = 16;  // Particles::realArrays()
inline constexpr std::size_t kParticleRecord = kParticleReals + 3 + 2;

inline void writeParticleRecord(double* r, const Particles& p, std::size_t i, std::uint64_t key) {
  const auto reals = p.realArrays();
  const auto ints = p.intArrays();
  for (std::size_t a = 0; a < kParticleReals; ++a) r[a] = (*reals[a])[i];
  for (std::size_t a = 0; a < 3; ++a) r[kParticleReals + a] = bitsAsDouble((*ints[a])[i]);
  r[kParticleReals + 3] = bitsAsDouble(p.id[i]);
  r[kParticleReals + 4] = bitsAsDouble(key);
}

inline std::uint64_t recordKey(const double* r) { return doubleAsBits<std::uint64_t>(r[kParticleReals + 4]); }

// Particle k of p (already sized) from a record; returns the key.
inline std::uint64_t readParticleRecord(const double* r, Particles& p, std::size_t k) {
  const auto reals = p.realArrays();
  const auto ints = p.intArrays();
  for (std::size_t a = 0; a < kParticleReals; ++a) (*reals[a])[k] = r[a];
  for (std::size_t a = 0; a < 3; ++a) (*ints[a])[k] = doubleAsBits<std::int32_t>(r[kParticleReals + a]);
  p.id[k] = doubleAsBits<std::int64_t>(r[kParticleReals + 3]);
  return recordKey(r);
}

}  // namespace jamflow::parallel
