// Matrix products with bf16 operands and an f32 result through oneDNN's matmul primitive, whose
// AVX512_BF16 kernels (vdpbf16ps) multiply twice as many pairs per instruction as an fp32 FMA. The learner
// uses them for its networks' hidden-to-hidden layers (256 x 256 in the paper's network) when
// learner.matmul_precision is BF16; everything else stays fp32 (common/learning/mlp.h says what).
//
// A bf16 number is the upper 16 bits of an fp32 one (the same exponent range, 8 bits of mantissa), stored
// here as uint16_t.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace rqf {

// The precision of the learner's hidden-to-hidden matrix products.
enum class MatmulPrecision { kFp32, kBf16 };

const char* MatmulPrecisionName(MatmulPrecision precision);

// Empty if this CPU runs bf16 products natively, else a message that names the missing feature
// (AVX512_BF16) and what oneDNN found instead. Asks oneDNN (the ISA it dispatches to, which
// DNNL_MAX_CPU_ISA can lower), so the answer is the kernels that would run.
std::string Bf16MatmulUnsupportedReason();

// Rounds n floats to bf16, to nearest with ties to even (vcvtneps2bf16 where the build targets it, which
// also flushes denormals to zero); a NaN stays a NaN.
void RoundToBf16(const float* in, uint16_t* out, int64_t n);
// The float of each of n bf16 numbers (exact).
void Bf16ToFloat(const uint16_t* in, float* out, int64_t n);

// What Bf16Matmul applies to its fp32 result in the kernel, before C is stored: nothing, or a bias per row of C
// (fp32, m) and then tanh or ReLU (in fp32, on the fp32 accumulators).
enum class Bf16Epilogue { kNone, kBiasTanh, kBiasRelu };

// Bf16Matmul: C = op(A) op(B) for one fixed shape, where op(A) is (m x k), op(B) is (k x n) and C is
// (m x n); A and B are bf16, C is f32 and is overwritten. All three are column-major (Eigen's layout) and
// dense (leading dimension = rows). op(A) = A, a stored (m x k), or A^T of a stored (k x m) when
// transpose_a; the same for B.
// The oneDNN primitive is created once, in the constructor (the learner's shapes are fixed per network and
// batch). Run executes it on the calling thread: oneDNN's OpenMP is set to 1 thread there, since the
// learner runs its agents in parallel on its own ThreadPool.
// REQUIRES: Bf16MatmulUnsupportedReason() is empty (dies otherwise).
// Thread safety: one object per thread (Run uses the object's own scratch memory).
class Bf16Matmul {
 public:
  Bf16Matmul(int m, int k, int n, bool transpose_a, bool transpose_b, Bf16Epilogue epilogue = Bf16Epilogue::kNone);
  ~Bf16Matmul();
  Bf16Matmul(const Bf16Matmul&) = delete;
  Bf16Matmul& operator=(const Bf16Matmul&) = delete;

  int m() const { return m_; }
  int k() const { return k_; }
  int n() const { return n_; }

  // bias: (m), read with kBiasTanh and kBiasRelu only.
  void Run(const uint16_t* a, const uint16_t* b, float* c, const float* bias = nullptr);

  // oneDNN's name of the kernel it chose, e.g. "brg:avx512_core_bf16".
  std::string ImplementationName() const;

 private:
  struct Impl;
  int m_, k_, n_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rqf
