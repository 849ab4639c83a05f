// What a thread pays for records that another thread writes: the step's two passes in miniature. N 64-byte
// records, split in contiguous shares over the OpenMP threads:
//   pass A (the drift):  each thread reads and rewrites its own records in order;
//   pass B (the kernel): each thread reads, for each own record, 12 partners within ±WINDOW places of it;
// barriers between the passes. "shared" lets partners cross into the next share, as the neighbour list's do
// (the boundary records of a share are then written by one core and read by the other every step);
// "private" reflects them back into the thread's own share (the same pattern, no record crosses cores).
// The difference is the cost of moving boundary records between cores (bench/RESULTS.md).
// usage: jamflow_boundary_records [N [WINDOW [STEPS]]]   (defaults 9763 700 4000; OMP_NUM_THREADS threads)
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

struct alignas(64) Record {
  double x, y, z, radius, vx, vy, vz, pad;
};

struct Costs {
  double pass_a = 0.0, pass_b = 0.0;  // ns per own record and step, thread 0
};

Costs measure(long n, long window, int steps, bool shared) {
  constexpr int kPartners = 12;
  const int threads = omp_get_max_threads();
  const auto un = static_cast<std::size_t>(n);
  std::vector<Record> records(un);
  std::vector<double> force(un, 0.0), velocity(un, 0.0);
  std::vector<std::uint32_t> partners(un * kPartners);
  std::mt19937 rng(1);
  for (long i = 0; i < n; ++i) {
    records[static_cast<std::size_t>(i)] = {static_cast<double>(i), 0, 0, 0.5, 0, 0, 0, 0};
    const long t = i * threads / n, lo = t * n / threads, hi = (t + 1) * n / threads;
    for (int k = 0; k < kPartners; ++k) {
      long j = i + static_cast<long>(rng() % static_cast<unsigned>(2 * window + 1)) - window;
      j = (j % n + n) % n;
      if (!shared) {
        if (j < lo) j = lo + (lo - j) % (hi - lo);
        if (j >= hi) j = hi - 1 - (j - hi) % (hi - lo);
      }
      partners[static_cast<std::size_t>(i) * kPartners + static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(j);
    }
    std::sort(partners.begin() + i * kPartners, partners.begin() + (i + 1) * kPartners);
  }
  double seconds_a = 0.0, seconds_b = 0.0;
  long own = 0;
#pragma omp parallel
  {
    const long t = omp_get_thread_num(), lo = t * n / threads, hi = (t + 1) * n / threads;
    double a = 0.0, b = 0.0;
    for (int s = 0; s < steps; ++s) {
      const double t0 = omp_get_wtime();
      for (long i = lo; i < hi; ++i) {
        const auto u = static_cast<std::size_t>(i);
        Record r = records[u];
        velocity[u] += 1e-3 * force[u];
        r.x += 1e-6 * velocity[u];
        r.vx = velocity[u];
        records[u] = r;
      }
      a += omp_get_wtime() - t0;
#pragma omp barrier
      const double t1 = omp_get_wtime();
      for (long i = lo; i < hi; ++i) {
        const auto u = static_cast<std::size_t>(i);
        double sum = 0.0;
        for (int k = 0; k < kPartners; ++k) {
          const Record& o = records[partners[u * kPartners + static_cast<std::size_t>(k)]];
          const double d = records[u].x - o.x;
          sum += d * d * 1e-9 + o.vx;
        }
        force[u] = sum * 1e-12;
      }
      b += omp_get_wtime() - t1;
#pragma omp barrier
    }
    if (t == 0) {
      seconds_a = a;
      seconds_b = b;
      own = hi - lo;
    }
  }
  const double per = 1e9 / (static_cast<double>(steps) * static_cast<double>(own));
  return {seconds_a * per, seconds_b * per};
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 9763;
  const long window = argc > 2 ? std::atol(argv[2]) : 700;
  const int steps = argc > 3 ? std::atoi(argv[3]) : 4000;
  if (n < 2 * omp_get_max_threads() || window < 1 || window >= n / 2 || steps < 1) {
    std::fprintf(stderr, "jamflow_boundary_records: need N >= 2 threads, 1 <= WINDOW < N/2, STEPS >= 1\n");
    return 2;
  }
  for (const bool shared : {true, false}) {
    const Costs c = measure(n, window, steps, shared);
    std::printf("%d threads, N %ld, window %ld, partners %s: pass A %.2f ns, pass B %.2f ns per record and step\n",
                omp_get_max_threads(), n, window, shared ? "shared" : "private", c.pass_a, c.pass_b);
  }
  return 0;
}
