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

}  // namespace rqf
