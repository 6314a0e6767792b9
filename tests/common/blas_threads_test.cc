// The BLAS warning for the learner's log: a kernel pinned by OPENBLAS_CORETYPE is named, with what it costs and
// how to undo it; nothing is said when the environment leaves the choice to OpenBLAS.
#include "common/blas_threads.h"

#include <cstdlib>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace rqf {
namespace {

// Sets OPENBLAS_CORETYPE for one test and puts back what was there. (OpenBLAS read it when it loaded; the
// warning reads the environment as it is now.)
class ScopedCoretype {
 public:
  explicit ScopedCoretype(const char* value) {
    if (const char* old = std::getenv("OPENBLAS_CORETYPE")) old_ = old;
    Set(value);
  }
  ~ScopedCoretype() { Set(old_ ? old_->c_str() : nullptr); }

 private:
  static void Set(const char* value) {
    if (value != nullptr) {
      setenv("OPENBLAS_CORETYPE", value, 1);
    } else {
      unsetenv("OPENBLAS_CORETYPE");
    }
  }

  std::optional<std::string> old_;
};

TEST(BlasThreadsTest, APinnedKernelIsNamedWithItsCostAndTheWayBack) {
  if (BlasKernelName() == "eigen") GTEST_SKIP() << "built without OpenBLAS (RQF_OPENBLAS=OFF)";
  ScopedCoretype pinned("Haswell");
  const std::string warning = BlasKernelPinnedWarning();
  EXPECT_NE(warning.find("OPENBLAS_CORETYPE=Haswell"), std::string::npos) << warning;
  EXPECT_NE(warning.find("(now " + BlasKernelName() + ")"), std::string::npos) << warning;
  EXPECT_NE(warning.find("Unset it"), std::string::npos) << warning;
}

TEST(BlasThreadsTest, NothingIsSaidWhenOpenBlasChoosesTheKernel) {
  ScopedCoretype unset(nullptr);
  EXPECT_EQ(BlasKernelPinnedWarning(), "");
  ScopedCoretype empty("");
  EXPECT_EQ(BlasKernelPinnedWarning(), "");
}

}  // namespace
}  // namespace rqf
