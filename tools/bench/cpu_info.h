// The machine a benchmark ran on, for its JSON line: numbers from AVX-512 and AVX2-only CPUs differ by
// ~2-3x (/work/shared/FACTS.md §9), so every figure carries the CPU it was measured on.
#pragma once

#include <string>

namespace rqf::bench {

struct CpuInfo {
  std::string model;      // /proc/cpuinfo "model name" ("unknown" where absent)
  std::string cpu_isa;    // the widest vector ISA the CPU has: "AVX-512-BF16", "AVX-512", "AVX2", "SSE4.2", "other"
  std::string build_isa;  // the widest one this binary was compiled for (-march), the same names
  int cores = 0;          // online logical CPUs
};

CpuInfo ReadCpuInfo();

// `"cpu_model": "...", "cpu_isa": "...", "build_isa": "...", "cpu_cores": N` (no braces), for a JSON object.
std::string CpuJsonFields(const CpuInfo& cpu);

}  // namespace rqf::bench
