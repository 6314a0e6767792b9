// Measures the single-precision FMA peak of this machine's cores: independent FMA chains on
// register-resident vectors of the widest width the compiler targets (-march=native), one chain set
// per thread, all threads at once. The learner benchmark reports its GFLOP/s against this figure, and its
// bf16 update's against the bf16 dot-product peak measured the same way.
#pragma once

namespace rqf::bench {

// GFLOP/s of `num_threads` threads running FMAs concurrently, the best of 5 rounds within about `seconds`.
double MeasureFmaPeakGflops(int num_threads, double seconds = 0.3);

// The same with AVX512_BF16 dot products (vdpbf16ps: 16 lanes x 2 bf16 pairs = 64 FLOP per instruction, fp32
// accumulation), the peak of the learner's bf16 products. 0 if this CPU has no AVX512_BF16.
double MeasureBf16DotPeakGflops(int num_threads, double seconds = 0.3);

}  // namespace rqf::bench
