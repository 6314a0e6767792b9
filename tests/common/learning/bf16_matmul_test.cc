#include "common/learning/bf16_matmul.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "common/eigen_types.h"

namespace rqf {
namespace {

#define SKIP_WITHOUT_BF16()                                                       \
  do {                                                                            \
    if (const std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) \
      GTEST_SKIP() << "no bf16 products on this CPU: " << reason;                 \
  } while (0)

float Bf16Of(float x) {
  uint16_t b;
  RoundToBf16(&x, &b, 1);
  float y;
  Bf16ToFloat(&b, &y, 1);
  return y;
}

TEST(Bf16RoundingTest, RoundsToNearestWithTiesToEven) {
  EXPECT_EQ(Bf16Of(1.0f), 1.0f);
  // bf16 has 7 stored mantissa bits: the step above 1 is 2^-7.
  EXPECT_EQ(Bf16Of(1.0f + 0.4f * 0x1p-7f), 1.0f);
  EXPECT_EQ(Bf16Of(1.0f + 0.6f * 0x1p-7f), 1.0f + 0x1p-7f);
  EXPECT_EQ(Bf16Of(1.0f + 0.5f * 0x1p-7f), 1.0f);                        // tie: to the even 1.0
  EXPECT_EQ(Bf16Of(1.0f + 1.5f * 0x1p-7f), 1.0f + 2 * 0x1p-7f);          // tie: to the even 1 + 2^-6
  EXPECT_EQ(Bf16Of(-2.5f), -2.5f);
  EXPECT_TRUE(std::isinf(Bf16Of(std::numeric_limits<float>::infinity())));
  EXPECT_TRUE(std::isnan(Bf16Of(std::numeric_limits<float>::quiet_NaN())));
  // A NaN whose payload is only in the dropped bits must not become an infinity.
  uint32_t bits = 0x7f800001u;
  float nan;
  std::memcpy(&nan, &bits, sizeof nan);
  EXPECT_TRUE(std::isnan(Bf16Of(nan)));
}

// Long arrays go through the vector path (vcvtneps2bf16 where the build targets it): it must round as the
// one-at-a-time path does, ties and NaN included (denormals aside, which the instruction flushes).
TEST(Bf16RoundingTest, LongArraysRoundAsSingleNumbersDo) {
  std::vector<float> x;
  for (int i = 0; i < 1000; ++i) x.push_back(std::ldexp(1.0f + float(i % 256) * 0x1p-15f, (i % 40) - 20) * (i % 3 ? 1 : -1));
  x[17] = 1.0f + 0.5f * 0x1p-7f;  // ties
  x[18] = 1.0f + 1.5f * 0x1p-7f;
  x[19] = std::numeric_limits<float>::quiet_NaN();
  x[20] = std::numeric_limits<float>::infinity();
  std::vector<uint16_t> whole(x.size());
  RoundToBf16(x.data(), whole.data(), int64_t(x.size()));
  for (size_t i = 0; i < x.size(); ++i) {
    uint16_t one;
    RoundToBf16(&x[i], &one, 1);
    if (std::isnan(x[i])) {
      EXPECT_TRUE((whole[i] & 0x7f80) == 0x7f80 && (whole[i] & 0x7f) != 0) << i;
    } else {
      EXPECT_EQ(whole[i], one) << "element " << i << " = " << x[i];
    }
  }
}

// Column-major op(A) op(B) of bf16-exact inputs: the product must equal the fp32 product of the same
// numbers up to fp32 summation order.
void ExpectProductMatchesEigen(int m, int k, int n, bool transpose_a, bool transpose_b) {
  Matrix<float> a = transpose_a ? Matrix<float>::Random(k, m) : Matrix<float>::Random(m, k);
  Matrix<float> b = transpose_b ? Matrix<float>::Random(n, k) : Matrix<float>::Random(k, n);
  std::vector<uint16_t> a16(a.size()), b16(b.size());
  RoundToBf16(a.data(), a16.data(), a.size());
  RoundToBf16(b.data(), b16.data(), b.size());
  Bf16ToFloat(a16.data(), a.data(), a.size());
  Bf16ToFloat(b16.data(), b.data(), b.size());
  const Matrix<float> op_a = transpose_a ? Matrix<float>(a.transpose()) : a;
  const Matrix<float> op_b = transpose_b ? Matrix<float>(b.transpose()) : b;
  const Matrix<float> expected = op_a * op_b;

  Bf16Matmul product(m, k, n, transpose_a, transpose_b);
  Matrix<float> c = Matrix<float>::Constant(m, n, 1e9f);  // overwritten, not accumulated into
  product.Run(a16.data(), b16.data(), c.data());
  EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-5f * k)
      << m << " x " << k << " x " << n << " transposes " << transpose_a << transpose_b << " by "
      << product.ImplementationName();
}

TEST(Bf16MatmulTest, ProductsOfEveryTransposeMatchTheFp32ProductOfTheRoundedOperands) {
  SKIP_WITHOUT_BF16();
  for (bool ta : {false, true}) {
    for (bool tb : {false, true}) {
      ExpectProductMatchesEigen(/*m=*/256, /*k=*/256, /*n=*/96, ta, tb);
      ExpectProductMatchesEigen(/*m=*/7, /*k=*/5, /*n=*/3, ta, tb);  // odd, tiny shapes
    }
  }
}

TEST(Bf16MatmulTest, TheEpilogueAddsTheBiasPerRowThenAppliesTanhOrRelu) {
  SKIP_WITHOUT_BF16();
  const int m = 64, k = 32, n = 40;
  Matrix<float> a = Matrix<float>::Random(m, k), b = Matrix<float>::Random(k, n);
  const Vector<float> bias = Vector<float>::Random(m);
  std::vector<uint16_t> a16(a.size()), b16(b.size());
  RoundToBf16(a.data(), a16.data(), a.size());
  RoundToBf16(b.data(), b16.data(), b.size());
  Bf16ToFloat(a16.data(), a.data(), a.size());
  Bf16ToFloat(b16.data(), b.data(), b.size());
  Matrix<float> z = a * b;
  z.colwise() += bias;
  for (Bf16Epilogue epilogue : {Bf16Epilogue::kBiasTanh, Bf16Epilogue::kBiasRelu}) {
    Bf16Matmul product(m, k, n, /*transpose_a=*/false, /*transpose_b=*/false, epilogue);
    Matrix<float> c(m, n);
    product.Run(a16.data(), b16.data(), c.data(), bias.data());
    const Matrix<float> expected = epilogue == Bf16Epilogue::kBiasTanh ? Matrix<float>(z.array().tanh())
                                                                       : Matrix<float>(z.array().max(0.f));
    EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-5f) << (epilogue == Bf16Epilogue::kBiasTanh ? "tanh" : "relu");
  }
}

TEST(Bf16MatmulTest, UsesTheAvx512Bf16Kernels) {
  SKIP_WITHOUT_BF16();
  Bf16Matmul product(/*m=*/256, /*k=*/256, /*n=*/512, /*transpose_a=*/false, /*transpose_b=*/false);
  EXPECT_NE(product.ImplementationName().find("bf16"), std::string::npos) << product.ImplementationName();
}

TEST(Bf16MatmulTest, UnsupportedReasonNamesTheMissingFeatureWhenOneDnnIsCappedBelowIt) {
  // What a CPU without AVX512_BF16 gets; DNNL_MAX_CPU_ISA caps oneDNN before its first use, which is why
  // this runs in a child process.
  const std::string command =
      "DNNL_MAX_CPU_ISA=AVX512_CORE_VNNI " + std::filesystem::read_symlink("/proc/self/exe").string() +
      " --gtest_filter=Bf16MatmulTest.DISABLED_PrintUnsupportedReason --gtest_also_run_disabled_tests 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[512];
  while (fgets(buffer, sizeof buffer, pipe)) output += buffer;
  pclose(pipe);
  EXPECT_NE(output.find("reason: bf16 matrix products need a CPU with AVX512_BF16"), std::string::npos) << output;
  EXPECT_NE(output.find("DNNL_MAX_CPU_ISA=AVX512_CORE_VNNI"), std::string::npos) << output;
}

TEST(Bf16MatmulTest, DISABLED_PrintUnsupportedReason) {
  std::printf("reason: %s\n", Bf16MatmulUnsupportedReason().c_str());
}

}  // namespace
}  // namespace rqf
