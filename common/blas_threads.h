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

}  // namespace rqf
