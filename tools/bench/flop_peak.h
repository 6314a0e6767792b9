// Measures the single-precision FMA peak of this machine's cores: independent FMA chains on
// register-resident vectors of the widest width the compiler targets (-march=native), one chain set
// per thread, all threads at once. The learner benchmark reports its GFLOP/s against this figure.
#pragma once

namespace rqf::bench {

// GFLOP/s of `num_threads` threads running FMAs concurrently for about `seconds`.
double MeasureFmaPeakGflops(int num_threads, double seconds = 0.3);

}  // namespace rqf::bench
