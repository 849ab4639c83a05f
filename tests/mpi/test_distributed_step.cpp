// The distributed step under MPI (run by CTest with mpirun at 1–4 ranks): every rank makes the same state,
// keeps its part (DistributedSystem) and steps it; a single-process System steps the whole state beside it.
// Over 800 steps at γ̇ = 0.1 (strain 1.6: the offset goes round the period more than once, particles cross the
// sheared faces and migrate at every list build):
//   - the gathered state equals the single process's bit for bit (every array of every particle, in the same
//     storage order) at 8 points, and every own row holds the whole system's partners in the same order (near
//     prefix included);
//   - the correlators' view (Gather::correlators) brings every watched tracer's velocity, y and nonaffine
//     displacement to rank 0 with the single process's bits, into a mirror whose order and other particles
//     stay as they were;
//   - the contact measures agree within 1e-12 relatively (sums over ranks are added in another order),
//     exactly at R = 1;
//   - half-way, the checkpoint of the distributed state (gathered on rank 0) is the single process's checkpoint
//     byte for byte, and the second half continues from it on R − 1 ranks (1 at R = 1), compared the same way.
// Cases: starts right after the set-up and between list builds (37 steps in); every factorisation of R;
// boundary-driven and SLLOD; mono- and bidisperse; measured, observed and unobserved steps mixed as a run mixes them;
// and a dilute box of 40 cells per side, whose storage order is tiled (boundary-driven, monodisperse).
// Usage: jamflow_mpi_distributed_step_test [STEPS [every]]   (every: compare after each step)
#include <mpi.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "jamflow/checkpoint.hpp"
#include "jamflow/config.hpp"
#include "jamflow/parallel/distributed_system.hpp"
#include "jamflow/system.hpp"
#include "mpi_test_util.hpp"

using namespace jamflow;

namespace {

bool sameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Particles differing between a and b (any array, any bit), or a.size() + 1 when the sizes differ.
std::size_t differingParticles(const Particles& a, const Particles& b) {
  if (a.size() != b.size()) return a.size() + 1;
  const auto ra = a.realArrays(), rb = b.realArrays();
  const auto ia = a.intArrays(), ib = b.intArrays();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    bool same = a.id[i] == b.id[i];
    for (std::size_t k = 0; k < ra.size(); ++k) same = same && sameBits((*ra[k])[i], (*rb[k])[i]);
    for (std::size_t k = 0; k < ia.size(); ++k) same = same && (*ia[k])[i] == (*ib[k])[i];
    differ += same ? 0 : 1;
  }
  return differ;
}

// The largest relative difference of the measures (tensor components relative to the tensor's largest).
double measureDifference(const ContactMeasures& a, const ContactMeasures& b) {
  double worst = 0.0;
  auto rel = [&](double x, double y, double scale) {
    if (scale > 0.0) worst = std::max(worst, std::abs(x - y) / scale);
    else if (x != y) worst = INFINITY;
  };
  for (const auto& [ta, tb] : {std::pair{a.elastic, b.elastic}, std::pair{a.dashpot, b.dashpot}}) {
    double scale = 0.0;
    for (double v : ta) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < 6; ++k) rel(ta[k], tb[k], scale);
  }
  rel(a.elastic_energy, b.elastic_energy, std::abs(a.elastic_energy));
  rel(a.dissipation, b.dissipation, std::abs(a.dissipation));
  rel(a.contacts, b.contacts, std::abs(a.contacts));
  rel(a.max_overlap, b.max_overlap, std::abs(a.max_overlap));
  return worst;
}

// Own rows of this rank that differ from the whole system's (partners by id, in order; near counts).
std::size_t differingRows(const System& whole, const parallel::DistributedSystem& parts) {
  const Particles& wp = whole.particles();
  const NeighborList& wl = whole.neighborList();
  std::vector<std::size_t> place(wp.size());
  for (std::size_t i = 0; i < wp.size(); ++i) place[static_cast<std::size_t>(wp.id[i])] = i;
  const System& local = parts.local();
  const Particles& lp = local.particles();
  const NeighborList& ll = local.neighborList();
  std::size_t differ = 0;
  for (std::size_t k = 0; k < lp.size(); ++k) {
    if (!parts.isOwn()[k]) continue;
    const std::size_t i = place[static_cast<std::size_t>(lp.id[k])];
    bool same = wl.count(i) == ll.count(k) && (wl.nearValid() == ll.nearValid()) &&
                (!wl.nearValid() || wl.nearCounts()[i] == ll.nearCounts()[k]);
    for (std::uint32_t m = 0; same && m < wl.count(i); ++m) same = wp.id[wl.neighbor(i, m)] == lp.id[ll.neighbor(k, m)];
    differ += same ? 0 : 1;
  }
  return differ;
}

bool exactlyEqual(const ContactMeasures& a, const ContactMeasures& b) { return measureDifference(a, b) == 0.0; }

}  // namespace

int main(int argc, char** argv) {
  const test::MpiSession mpi(argc, argv);
  long failures = 0, cases = 0, comparisons = 0;
  double worst_measure = 0.0;
  std::int64_t crossings = 0, builds = 0;
  const std::int64_t n_steps = argc > 1 ? std::stoll(argv[1]) : 800;
  const bool every_step = argc > 2;  // compare after every step (to find where a difference starts)
  // Steps [first, last) of `whole` and `parts` side by side (on the ranks of `comm`), compared as said above.
  auto runPhase = [&](System& whole, parallel::DistributedSystem& parts, MPI_Comm comm, std::int64_t first,
                      std::int64_t last, const std::string& label) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    long phase_failures = 0;
    // The correlators' view: only the tracers' values come to rank 0, each into the slot of its id in a mirror
    // whose storage order stays as it was. Every third id (at N = 2000 OnTheFlyAnalysis::tracerIds would take
    // them all), so that the others are left behind.
    std::vector<std::int64_t> tracers;
    for (std::size_t id = 0; id < whole.particles().size(); id += 3) tracers.push_back(static_cast<std::int64_t>(id));
    parts.watchTracers(tracers);
    System mirror = whole;
    const std::vector<std::int64_t> mirror_ids = mirror.particles().id;
    for (std::int64_t s = first; s < last; ++s) {
      const bool measure = s % 5 == 0, observed = measure || s % 7 == 0;
      const ContactMeasures a = whole.step(measure, observed);
      const ContactMeasures b = parts.step(measure, observed);
      if (measure) {
        const double d = measureDifference(a, b);
        worst_measure = std::max(worst_measure, d);
        if (d > 1e-12 || (size == 1 && !exactlyEqual(a, b))) ++phase_failures;
      }
      if (s % 100 == 99 || s + 1 == last || every_step) {
        whole.settle();
        const Particles gathered = parts.gather();
        if (const std::size_t rows = differingRows(whole, parts); rows != 0) {
          std::printf("  %s step %lld: rank %d: %zu own rows differ from the whole system's\n", label.c_str(),
                      static_cast<long long>(s + 1), rank, rows);
          ++phase_failures;
        }
        ++comparisons;
        parts.gatherInto(mirror, parallel::DistributedSystem::Gather::correlators);
        if (rank == 0) {
          const Particles& w = whole.particles();
          const Particles& m = mirror.particles();
          std::vector<std::size_t> in_whole(w.size()), in_mirror(m.size());
          for (std::size_t i = 0; i < w.size(); ++i) in_whole[static_cast<std::size_t>(w.id[i])] = i;
          for (std::size_t i = 0; i < m.size(); ++i) in_mirror[static_cast<std::size_t>(m.id[i])] = i;
          std::size_t differ_tracers = m.id == mirror_ids && mirror.stepCount() == whole.stepCount() ? 0 : 1;
          for (const std::int64_t id : tracers) {
            const std::size_t iw = in_whole[static_cast<std::size_t>(id)], im = in_mirror[static_cast<std::size_t>(id)];
            differ_tracers += !(sameBits(w.vx[iw], m.vx[im]) && sameBits(w.vy[iw], m.vy[im]) &&
                                sameBits(w.vz[iw], m.vz[im]) && sameBits(w.y[iw], m.y[im]) &&
                                sameBits(w.dx_na[iw], m.dx_na[im]) && sameBits(w.dy_na[iw], m.dy_na[im]) &&
                                sameBits(w.dz_na[iw], m.dz_na[im]));
          }
          if (differ_tracers != 0) {
            std::printf("  %s step %lld: the correlators' view differs (%zu tracers, or the mirror's order or step)\n",
                        label.c_str(), static_cast<long long>(s + 1), differ_tracers);
            ++phase_failures;
          }
          const std::size_t differ = differingParticles(whole.particles(), gathered);
          if (differ != 0) {
            std::printf("  %s step %lld: %zu particles differ\n", label.c_str(), static_cast<long long>(s + 1), differ);
            ++phase_failures;
          }
        }
      }
    }
    MPI_Allreduce(MPI_IN_PLACE, &phase_failures, 1, MPI_LONG, MPI_SUM, comm);
    return phase_failures;
  };
  // The second half runs on R − 1 ranks (1 at R = 1) from the checkpoint the first half's ranks wrote.
  const int later_size = std::max(1, mpi.size - 1);
  MPI_Comm later = MPI_COMM_NULL;
  MPI_Comm_split(MPI_COMM_WORLD, mpi.rank < later_size ? 0 : MPI_UNDEFINED, mpi.rank, &later);
  const std::int64_t half = n_steps / 2;
  // φ = 0.009 (a dilute gas in a box of 40 cells per side): the storage order's y-tiles (neighbor_list.hpp).
  for (const double phi : {0.639, 0.009})
    for (const char* driving : {"boundary", "sllod"})
      for (const char* dispersity : {"mono", "bi"})
        for (const std::int64_t head_start : {0, 37}) {
          if (phi < 0.1 && (std::string(driving) != "boundary" || std::string(dispersity) != "mono")) continue;
          Config cfg;
          cfg.n = 2000;
          cfg.phi = phi;
          cfg.dispersity = dispersity;
          cfg.driving = driving;
          cfg.rate = 0.1;
          cfg.dt = 0.02;
          System start(cfg);
          start.initialiseRandom(11, true);
          // A start between list builds too (the whole system stepped on its own first), as a checkpoint holds it.
          for (std::int64_t s = 0; s < head_start; ++s) start.step(s % 5 == 0, s % 3 == 0);
          start.settle();
          const std::size_t builds_before = start.neighborList().builds();
          const int cells = NeighborList::cellsPerSide(start.box().length(), start.neighborList().listRadius());
          if (phi < 0.1 && NeighborList::tiles(cells) < 2) {
            if (mpi.rank == 0) std::printf("  phi %g: %d cells per side, not tiled\n", phi, cells);
            ++failures;
          }
          for (const ProcessorGrid& grid : test::gridsFor(mpi.size, cells)) {
            ++cases;
            const std::string label = std::string(driving) + " " + dispersity + " phi " + std::to_string(phi) +
                                      " from step " + std::to_string(head_start) + " grid " + grid.text();
            System whole = start;
            long case_failures = 0;
            std::string checkpoint;
            RunState run;
            run.config_toml = cfg.toToml();
            {
              parallel::DistributedSystem parts(MPI_COMM_WORLD, start, grid);
              case_failures += runPhase(whole, parts, MPI_COMM_WORLD, 0, half, label);
              // The checkpoint of the distributed run is the single process's, byte for byte.
              System gathered = start;
              parts.gatherInto(gathered);
              if (mpi.rank == 0) {
                checkpoint = serializeCheckpoint(gathered, run);
                if (checkpoint != serializeCheckpoint(whole, run)) {
                  std::printf("  %s step %lld: the checkpoints differ\n", label.c_str(), static_cast<long long>(half));
                  ++case_failures;
                }
              }
            }
            if (later != MPI_COMM_NULL) {
              unsigned long long bytes = checkpoint.size();
              MPI_Bcast(&bytes, 1, MPI_UNSIGNED_LONG_LONG, 0, later);
              checkpoint.resize(bytes);
              MPI_Bcast(checkpoint.data(), static_cast<int>(bytes), MPI_CHAR, 0, later);
              System resumed(cfg);
              RunState ignored;
              deserializeCheckpoint(checkpoint, "checkpoint", resumed, ignored);
              parallel::DistributedSystem parts(later, resumed, chooseProcessorGrid(later_size, cells));
              case_failures += runPhase(whole, parts, later, half, n_steps, label + " resumed on " +
                                        std::to_string(later_size) + " rank(s)");
            }
            if (mpi.rank == 0) {
              const Particles& p = whole.particles();
              for (std::size_t i = 0; i < p.size(); ++i) crossings += std::abs(p.iy[i]);
              builds += static_cast<std::int64_t>(whole.neighborList().builds() - builds_before);
            }
            MPI_Allreduce(MPI_IN_PLACE, &case_failures, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
            failures += case_failures;
          }
        }
  if (later != MPI_COMM_NULL) MPI_Comm_free(&later);
  if (mpi.rank == 0)
    std::printf("distributed step: %d rank(s), %ld cases, %ld state comparisons, %ld failures; %lld list builds, "
                "%lld crossings of the sheared faces; largest measure difference %.3g\n",
                mpi.size, cases, comparisons, failures, static_cast<long long>(builds),
                static_cast<long long>(crossings), worst_measure);
  return failures == 0 && cases > 0 ? 0 : 1;
}
