// What a thread pays for records that another thread writes: the step's two passes in miniature. N 64-byte
// records, split in contiguous shares over the OpenMP threads:
//   pass A (the drift):  each thread reads and rewrites its own records in order;
//   pass B (the kernel): each thread reads, for each own record, 12 partners within ±WINDOW places of it;
// barriers between the passes. "shared" lets partners cross into the next share, as the neighbour list's do
// (the boundary records of a share are then written by one core and read by the other every step);
// "private" reflects them back into the thread's own share (the same pattern, no record crosses cores).
// The difference is the cost of moving boundary records between cores (bench/RESULTS.md). Printed: the slowest
// thread's time per own record and step in each pass, after one untimed step; each thread first touches its share.
// usage: jamflow_boundary_records [N [WINDOW [STEPS]]]   (defaults 9763 700 4000; OMP_NUM_THREADS threads;
//        WINDOW below a share, so that "private" partners keep the pattern)
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

struct alignas(64) Record {
  double x, y, z, radius, vx, vy, vz, pad;
};

struct Costs {
  double pass_a = 0.0, pass_b = 0.0;  // ns per own record and step, the slowest thread
};

int teamSize() {
  int threads = 1;
#pragma omp parallel
#pragma omp single
  threads = omp_get_num_threads();
  return threads;
}

Costs measure(long n, long window, int steps, bool shared, int threads) {
  constexpr int kPartners = 12;
  const auto un = static_cast<std::size_t>(n);
  std::vector<Record> records(un);
  std::vector<double> force(un), velocity(un);
  std::vector<std::uint32_t> partners(un * kPartners);
  std::vector<double> per_thread_a(static_cast<std::size_t>(threads)), per_thread_b(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    const long t = omp_get_thread_num(), lo = t * n / threads, hi = (t + 1) * n / threads;
    std::mt19937 rng(static_cast<unsigned>(t) + 1);
    for (long i = lo; i < hi; ++i) {  // first touch by the owner
      const auto u = static_cast<std::size_t>(i);
      records[u] = {static_cast<double>(i), 0, 0, 0.5, 0, 0, 0, 0};
      force[u] = velocity[u] = 0.0;
      for (int k = 0; k < kPartners; ++k) {
        long j = i + static_cast<long>(rng() % static_cast<unsigned>(2 * window + 1)) - window;
        if (shared) {
          j = (j % n + n) % n;
        } else {  // reflected at the share's ends, before any periodic wrap
          if (j < lo) j = lo + (lo - j - 1) % (hi - lo);
          if (j >= hi) j = hi - 1 - (j - hi) % (hi - lo);
        }
        partners[u * kPartners + static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(j);
      }
      std::sort(partners.begin() + i * kPartners, partners.begin() + (i + 1) * kPartners);
    }
#pragma omp barrier
    double a = 0.0, b = 0.0;
    for (int s = 0; s <= steps; ++s) {  // step 0 warms up, untimed
      const double t0 = omp_get_wtime();
      for (long i = lo; i < hi; ++i) {
        const auto u = static_cast<std::size_t>(i);
        Record r = records[u];
        velocity[u] += 1e-3 * force[u];
        r.x += 1e-6 * velocity[u];
        r.vx = velocity[u];
        records[u] = r;
      }
      const double t1 = omp_get_wtime();
#pragma omp barrier
      const double t2 = omp_get_wtime();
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
      const double t3 = omp_get_wtime();
#pragma omp barrier
      if (s > 0) a += t1 - t0, b += t3 - t2;
    }
    const double per = 1e9 / (static_cast<double>(steps) * static_cast<double>(hi - lo));
    per_thread_a[static_cast<std::size_t>(t)] = a * per;
    per_thread_b[static_cast<std::size_t>(t)] = b * per;
  }
  return {*std::max_element(per_thread_a.begin(), per_thread_a.end()),
          *std::max_element(per_thread_b.begin(), per_thread_b.end())};
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 9763;
  const long window = argc > 2 ? std::atol(argv[2]) : 700;
  const int steps = argc > 3 ? std::atoi(argv[3]) : 4000;
  const int threads = teamSize();
  if (window < 1 || n < 2 * threads * (window + 1) || steps < 1) {
    std::fprintf(stderr, "jamflow_boundary_records: need WINDOW >= 1, N >= 2 x threads x (WINDOW + 1), STEPS >= 1\n");
    return 2;
  }
  for (const bool shared : {true, false}) {
    const Costs c = measure(n, window, steps, shared, threads);
    std::printf("%d threads, N %ld, window %ld, partners %s: pass A %.2f ns, pass B %.2f ns per record and step "
                "(slowest thread)\n",
                threads, n, window, shared ? "shared" : "private", c.pass_a, c.pass_b);
  }
  return 0;
}
