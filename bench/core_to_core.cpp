// Round trip of one cache line between two threads (std::thread, one spinning on each core): how long the
// machine takes to hand a written line from one core to another. jamflow's threads pay it for every record
// on their shared boundary at every step, so it bounds what a second thread gains at small N (thread_probe.hpp).
// usage: jamflow_core_to_core [ROUND_TRIPS]   prints the mean round trip in ns
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace {
alignas(64) std::atomic<int> turn{0};
}

int main(int argc, char** argv) {
  const long trips = argc > 1 ? std::atol(argv[1]) : 200000;
  std::thread partner([trips] {
    for (long i = 0; i < trips; ++i) {
      while (turn.load(std::memory_order_acquire) != 1) {
      }
      turn.store(0, std::memory_order_release);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < trips; ++i) {
    turn.store(1, std::memory_order_release);
    while (turn.load(std::memory_order_acquire) != 0) {
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  partner.join();
  std::printf("cache-line round trip between two threads: %.1f ns (%ld trips)\n",
              std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(trips), trips);
  return 0;
}
