#include "common/blas_threads.h"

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

}  // namespace rqf
