// The BLAS behind Eigen's matrix products (OpenBLAS when built with RQF_OPENBLAS) runs single-threaded:
// rqf parallelises across agents (one update) and across processes (actors), so a BLAS thread pool on top
// would only oversubscribe the cores.
#pragma once

#include <string>

namespace rqf {

// Idempotent and thread-safe; called by every Mlp constructor.
void UseSingleThreadedBlas();

// "OpenBLAS <version/config>, kernel <core>" or "Eigen (no BLAS)".
std::string BlasDescription();
// The kernel alone: OpenBLAS's core name (e.g. "Haswell", "Cooperlake"), or "eigen" without OpenBLAS.
// Float results are bit-identical only between runs with the same kernel (its summation order).
std::string BlasKernelName();

// When OPENBLAS_CORETYPE is set in the environment (some machines pin an older kernel, e.g. Haswell's AVX2 one,
// because old OpenBLAS builds computed wrongly with newer ones): a warning that names it and what it costs, for
// the learner's log at startup; else empty. On the AVX-512 Zen 4 machines a whole scaled run made 58 updates/s
// with Haswell's kernel against 89 with the CPU's own (docs/BENCHMARKS.md).
std::string BlasKernelPinnedWarning();

}  // namespace rqf
