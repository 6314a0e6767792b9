#include "common/blas_threads.h"

#include <cstdlib>
#include <mutex>

#ifdef RQF_HAVE_OPENBLAS
extern "C" {
void openblas_set_num_threads(int num_threads);
char* openblas_get_config(void);
char* openblas_get_corename(void);
}
#endif

namespace rqf {

void UseSingleThreadedBlas() {
#ifdef RQF_HAVE_OPENBLAS
  static std::once_flag once;
  std::call_once(once, [] { openblas_set_num_threads(1); });
#endif
}

std::string BlasDescription() {
#ifdef RQF_HAVE_OPENBLAS
  return std::string(openblas_get_config()) + ", kernel " + openblas_get_corename();
#else
  return "Eigen's own kernels (no BLAS)";
#endif
}

std::string BlasKernelName() {
#ifdef RQF_HAVE_OPENBLAS
  return openblas_get_corename();
#else
  return "eigen";
#endif
}

std::string BlasKernelPinnedWarning() {
#ifdef RQF_HAVE_OPENBLAS
  const char* pinned = std::getenv("OPENBLAS_CORETYPE");
  if (pinned == nullptr || *pinned == '\0') return "";
  return std::string("OPENBLAS_CORETYPE=") + pinned + " in the environment fixes OpenBLAS's kernel (now " +
         BlasKernelName() +
         ") whatever the CPU; on a CPU with wider vectors the learner's updates are slower (AVX-512 Zen 4: a "
         "scaled run at 58 updates/s with Haswell's kernel against 89 with the CPU's own, docs/BENCHMARKS.md). "
         "Unset it unless this OpenBLAS computes wrongly with the CPU's kernel (rqf-bench-learner checks); "
         "rqf-experiment and the benchmarks unset it by themselves";
#else
  return "";
#endif
}

}  // namespace rqf
