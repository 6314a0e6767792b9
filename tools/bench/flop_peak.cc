#include "tools/bench/flop_peak.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace rqf::bench {
namespace {

#if defined(__AVX512F__)
constexpr int kLanes = 16;
#elif defined(__AVX__)
constexpr int kLanes = 8;
#else
constexpr int kLanes = 4;
#endif
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));

// 2 * kLanes * kChains * iterations FLOPs; kChains independent accumulators hide the FMA latency.
constexpr int kChains = 12;

__attribute__((noinline)) float FmaKernel(long iterations, float seed) {
  Vec acc[kChains];
  const Vec a = Vec{} + seed;
  const Vec b = Vec{} + 0.999999f;
  for (int c = 0; c < kChains; ++c) acc[c] = Vec{} + float(c);
  for (long i = 0; i < iterations; ++i) {
    for (int c = 0; c < kChains; ++c) acc[c] = acc[c] * b + a;
  }
  float sum = 0;
  for (int c = 0; c < kChains; ++c)
    for (int l = 0; l < kLanes; ++l) sum += acc[c][l];
  return sum;
}

}  // namespace

double MeasureFmaPeakGflops(int num_threads, double seconds) {
  using Clock = std::chrono::steady_clock;
  // Calibrate the iteration count on one thread.
  long iterations = 1 << 20;
  for (;;) {
    const auto t0 = Clock::now();
    volatile float sink = FmaKernel(iterations, 1e-7f);
    (void)sink;
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (dt > seconds / 4) {
      iterations = long(iterations * (seconds / dt));
      break;
    }
    iterations *= 2;
  }
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  std::vector<double> elapsed(num_threads);
  for (int t = 0; t < num_threads; ++t) {
    threads.emplace_back([&, t] {
      ready.fetch_add(1);
      while (ready.load() < num_threads) {
      }
      const auto t0 = Clock::now();
      volatile float sink = FmaKernel(iterations, 1e-7f * (t + 1));
      (void)sink;
      elapsed[t] = std::chrono::duration<double>(Clock::now() - t0).count();
    });
  }
  for (auto& th : threads) th.join();
  double total = 0;
  for (double e : elapsed) total += 2.0 * kLanes * kChains * double(iterations) / e;
  return total * 1e-9;
}

}  // namespace rqf::bench
