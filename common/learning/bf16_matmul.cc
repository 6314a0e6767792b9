#include "common/learning/bf16_matmul.h"

#include <immintrin.h>
#include <omp.h>

#include <cstdlib>
#include <cstring>
#include <unordered_map>
#include <vector>

#include <oneapi/dnnl/dnnl.hpp>
#include <spdlog/spdlog.h>

namespace rqf {
namespace {

const char* IsaName(dnnl::cpu_isa isa) {
  switch (isa) {
    case dnnl::cpu_isa::sse41:
      return "SSE4.1";
    case dnnl::cpu_isa::avx:
      return "AVX";
    case dnnl::cpu_isa::avx2:
      return "AVX2";
    case dnnl::cpu_isa::avx2_vnni:
      return "AVX2_VNNI";
    case dnnl::cpu_isa::avx512_core:
      return "AVX512_CORE";
    case dnnl::cpu_isa::avx512_core_vnni:
      return "AVX512_CORE_VNNI";
    case dnnl::cpu_isa::avx512_core_bf16:
      return "AVX512_CORE_BF16";
    case dnnl::cpu_isa::avx512_core_amx:
      return "AVX512_CORE_AMX";
    default:
      return "another ISA";
  }
}

const dnnl::engine& CpuEngine() {
  static const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

// oneDNN runs OpenMP parallel regions of omp_get_max_threads() threads; inside a ThreadPool task that
// would be a second team per worker on the same cores. The setting is per thread, so once per thread.
void UseOneOpenMpThreadHere() {
  thread_local const bool set = [] {
    omp_set_num_threads(1);
    return true;
  }();
  (void)set;
}

// A (rows x cols) matrix, row-major, or column-major (the storage of its transpose).
dnnl::memory::desc Desc(int rows, int cols, dnnl::memory::data_type type, bool column_major) {
  using tag = dnnl::memory::format_tag;
  return dnnl::memory::desc({rows, cols}, type, column_major ? tag::ba : tag::ab);
}

}  // namespace

const char* MatmulPrecisionName(MatmulPrecision precision) {
  switch (precision) {
    case MatmulPrecision::kFp32:
      return "FP32";
    case MatmulPrecision::kBf16:
      return "BF16";
  }
  return "unknown";
}

std::string Bf16MatmulUnsupportedReason() {
  const dnnl::cpu_isa isa = dnnl::get_effective_cpu_isa();
  const unsigned need = static_cast<unsigned>(dnnl::cpu_isa::avx512_core_bf16);
  if ((static_cast<unsigned>(isa) & need) == need) return "";
  std::string reason = std::string("bf16 matrix products need a CPU with AVX512_BF16 (avx512_bf16 in /proc/cpuinfo); ") +
                       "oneDNN finds " + IsaName(isa) + " here";
  if (const char* max_isa = std::getenv("DNNL_MAX_CPU_ISA")) reason += std::string(" (DNNL_MAX_CPU_ISA=") + max_isa + ")";
  return reason + "; use learner.matmul_precision: FP32";
}

void RoundToBf16(const float* in, uint16_t* out, int64_t n) {
  int64_t i = 0;
#if defined(__AVX512BF16__) && defined(__AVX512F__)
  // vcvtneps2bf16 rounds the same way (to nearest even, NaN quiet), 16 at a time.
  for (; i + 16 <= n; i += 16) {
    const __m256bh packed = _mm512_cvtneps_pbh(_mm512_loadu_ps(in + i));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), reinterpret_cast<const __m256i&>(packed));
  }
#endif
  for (; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, in + i, sizeof bits);
    const bool nan = (bits & 0x7fffffffu) > 0x7f800000u;
    // Adding 0x7fff plus the lowest kept bit rounds to nearest, ties to even; a NaN keeps a mantissa bit.
    const uint32_t rounded = (bits + 0x7fffu + ((bits >> 16) & 1u)) >> 16;
    out[i] = nan ? uint16_t((bits >> 16) | 0x40u) : uint16_t(rounded);
  }
}

void Bf16ToFloat(const uint16_t* in, float* out, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    const uint32_t bits = uint32_t(in[i]) << 16;
    std::memcpy(out + i, &bits, sizeof bits);
  }
}

struct Bf16Matmul::Impl {
  dnnl::matmul primitive;
  dnnl::memory src, weights, dst, bias, scratchpad;
  bool has_bias = false;
  std::vector<uint8_t> scratch;
  dnnl::stream stream;
  std::string implementation;
};

// Column-major C = op(A) op(B) is, read row-major, C^T (n x m) = op(B)^T (n x k) . op(A)^T (k x m): oneDNN's
// src is op(B)^T, its weights op(A)^T, its dst C^T, each a plain row-major matrix or (for a transposed
// operand) a column-major one.
Bf16Matmul::Bf16Matmul(int m, int k, int n, bool transpose_a, bool transpose_b, Bf16Epilogue epilogue)
    : m_(m), k_(k), n_(n), impl_(std::make_unique<Impl>()) {
  if (const std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) {
    spdlog::critical("Bf16Matmul: {}", reason);
    std::abort();
  }
  using dt = dnnl::memory::data_type;
  const dnnl::engine& engine = CpuEngine();
  const auto src_md = Desc(n, k, dt::bf16, /*column_major=*/transpose_b);
  const auto weights_md = Desc(k, m, dt::bf16, /*column_major=*/transpose_a);
  const auto dst_md = Desc(n, m, dt::f32, /*column_major=*/false);
  dnnl::primitive_attr attr;
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  impl_->has_bias = epilogue != Bf16Epilogue::kNone;
  const dnnl::memory::desc bias_md({1, m}, dt::f32, dnnl::memory::format_tag::ab);  // one per column of C^T
  if (impl_->has_bias) {
    dnnl::post_ops ops;
    ops.append_eltwise(1.f, epilogue == Bf16Epilogue::kBiasTanh ? dnnl::algorithm::eltwise_tanh
                                                                : dnnl::algorithm::eltwise_relu,
                       0.f, 0.f);
    attr.set_post_ops(ops);
  }
  const dnnl::matmul::primitive_desc pd(
      impl_->has_bias ? dnnl::matmul::desc(src_md, weights_md, bias_md, dst_md)
                      : dnnl::matmul::desc(src_md, weights_md, dst_md),
      attr, engine);
  impl_->primitive = dnnl::matmul(pd);
  impl_->implementation = pd.impl_info_str();
  impl_->src = dnnl::memory(src_md, engine, DNNL_MEMORY_NONE);
  impl_->weights = dnnl::memory(weights_md, engine, DNNL_MEMORY_NONE);
  impl_->dst = dnnl::memory(dst_md, engine, DNNL_MEMORY_NONE);
  impl_->bias = dnnl::memory(bias_md, engine, DNNL_MEMORY_NONE);
  impl_->scratch.resize(pd.scratchpad_desc().get_size());
  impl_->scratchpad = dnnl::memory(pd.scratchpad_desc(), engine, impl_->scratch.data());
  impl_->stream = dnnl::stream(engine);
}

Bf16Matmul::~Bf16Matmul() = default;

void Bf16Matmul::Run(const uint16_t* a, const uint16_t* b, float* c, const float* bias) {
  UseOneOpenMpThreadHere();
  impl_->src.set_data_handle(const_cast<uint16_t*>(b));
  impl_->weights.set_data_handle(const_cast<uint16_t*>(a));
  impl_->dst.set_data_handle(c);
  std::unordered_map<int, dnnl::memory> args = {{DNNL_ARG_SRC, impl_->src},
                                                {DNNL_ARG_WEIGHTS, impl_->weights},
                                                {DNNL_ARG_DST, impl_->dst},
                                                {DNNL_ARG_SCRATCHPAD, impl_->scratchpad}};
  if (impl_->has_bias) {
    impl_->bias.set_data_handle(const_cast<float*>(bias));
    args.emplace(DNNL_ARG_BIAS, impl_->bias);
  }
  impl_->primitive.execute(impl_->stream, args);
  impl_->stream.wait();
}

std::string Bf16Matmul::ImplementationName() const { return impl_->implementation; }

}  // namespace rqf
