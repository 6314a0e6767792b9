// The OpenBLAS kernel a benchmark measures with. OpenBLAS picks its kernel when the library loads, from
// OPENBLAS_CORETYPE or, unset, from the CPU. Some machines set OPENBLAS_CORETYPE to an older kernel in their
// environment (old OpenBLAS builds computed wrongly with newer ones), which would have the benchmarks
// measure a kernel the CPU does not need.
#pragma once

#include <string>

namespace rqf {

// `choice`: "auto" (remove OPENBLAS_CORETYPE so that OpenBLAS detects the CPU), "inherit" (leave the
// environment alone), or a core name such as "Cooperlake". If the environment must change, re-executes
// the program once with `argv` (it does not return then); child processes inherit the change. Returns
// false if nothing had to change, or if re-executing failed (a message on stderr says so).
bool ReexecForBlasKernel(const std::string& choice, const char* program, char** argv);

}  // namespace rqf
