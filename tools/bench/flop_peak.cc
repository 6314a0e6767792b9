#include "tools/bench/flop_peak.h"

#include <immintrin.h>

#include <algorithm>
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

// 64 * kChains * iterations FLOPs. Compiled for AVX512_BF16 whatever the build's -march; called only
// where the CPU has it.
__attribute__((noinline, target("avx512f,avx512bf16"))) float Bf16DotKernel(long iterations, float seed) {
  __m512 acc[kChains];
  const __m512bh a = _mm512_cvtne2ps_pbh(_mm512_set1_ps(seed), _mm512_set1_ps(seed));
  const __m512bh b = _mm512_cvtne2ps_pbh(_mm512_set1_ps(0.5f), _mm512_set1_ps(0.5f));
  for (int c = 0; c < kChains; ++c) acc[c] = _mm512_set1_ps(float(c));
  for (long i = 0; i < iterations; ++i) {
    for (int c = 0; c < kChains; ++c) acc[c] = _mm512_dpbf16_ps(acc[c], a, b);
  }
  float sum = 0;
  for (int c = 0; c < kChains; ++c) sum += _mm512_reduce_add_ps(acc[c]);
  return sum;
}

// GFLOP/s of num_threads threads running kernel(iterations, seed) at once, each worth flops_per_iteration.
double MeasurePeak(float (*kernel)(long, float), double flops_per_iteration, int num_threads, double seconds);

}  // namespace

double MeasureFmaPeakGflops(int num_threads, double seconds) {
  return MeasurePeak(FmaKernel, 2.0 * kLanes * kChains, num_threads, seconds);
}

double MeasureBf16DotPeakGflops(int num_threads, double seconds) {
  if (!__builtin_cpu_supports("avx512bf16")) return 0;
  return MeasurePeak(Bf16DotKernel, 64.0 * kChains, num_threads, seconds);
}

namespace {

double MeasurePeak(float (*kernel)(long, float), double flops_per_iteration, int num_threads, double seconds) {
  using Clock = std::chrono::steady_clock;
  // Calibrate the iteration count on one thread.
  long iterations = 1 << 20;
  for (;;) {
    const auto t0 = Clock::now();
    volatile float sink = kernel(iterations, 1e-7f);
    (void)sink;
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (dt > seconds / 4) {
      iterations = long(iterations * (seconds / dt));
      break;
    }
    iterations *= 2;
  }
  // The best of kRounds rounds of seconds / kRounds: a peak is a maximum, and on a shared machine a round that
  // another process interrupts only reads low.
  constexpr int kRounds = 5;
  iterations = std::max(1L, iterations / kRounds);
  double best = 0;
  for (int round = 0; round < kRounds; ++round) {
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    std::vector<double> elapsed(num_threads);
    for (int t = 0; t < num_threads; ++t) {
      threads.emplace_back([&, t] {
        ready.fetch_add(1);
        while (ready.load() < num_threads) {
        }
        const auto t0 = Clock::now();
        volatile float sink = kernel(iterations, 1e-7f * (t + 1));
        (void)sink;
        elapsed[t] = std::chrono::duration<double>(Clock::now() - t0).count();
      });
    }
    for (auto& th : threads) th.join();
    double total = 0;
    for (double e : elapsed) total += flops_per_iteration * double(iterations) / e;
    best = std::max(best, total);
  }
  return best * 1e-9;
}

}  // namespace

}  // namespace rqf::bench
