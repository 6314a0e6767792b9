#include "tools/bench/blas_kernel.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace rqf {

bool ReexecForBlasKernel(const std::string& choice, const char* program, char** argv) {
#ifdef RQF_HAVE_OPENBLAS
  if (getenv("RQF_BENCH_BLAS_REEXEC")) return false;  // this is the re-executed process
  if (choice == "inherit") return false;
  const char* current = getenv("OPENBLAS_CORETYPE");
  if (choice == "auto") {
    if (!current) return false;
    unsetenv("OPENBLAS_CORETYPE");
  } else {
    if (current && choice == current) return false;
    setenv("OPENBLAS_CORETYPE", choice.c_str(), 1);
  }
  setenv("RQF_BENCH_BLAS_REEXEC", current ? current : "", 1);
  execv("/proc/self/exe", argv);
  std::fprintf(stderr, "%s: could not re-execute itself to select the BLAS kernel\n", program);
#endif
  return false;
}

}  // namespace rqf
