#include "tools/bench/cpu_info.h"

#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

namespace rqf::bench {
namespace {

std::string JsonEscaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out;
}

std::string Trim(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t");
  const size_t end = s.find_last_not_of(" \t\r\n");
  return begin == std::string::npos ? "" : s.substr(begin, end - begin + 1);
}

std::string WidestIsa(const std::set<std::string>& flags) {
  if (flags.count("avx512f") && flags.count("avx512_bf16")) return "AVX-512-BF16";
  if (flags.count("avx512f")) return "AVX-512";
  if (flags.count("avx2") && flags.count("fma")) return "AVX2";
  if (flags.count("sse4_2")) return "SSE4.2";
  return "other";
}

}  // namespace

CpuInfo ReadCpuInfo() {
  CpuInfo cpu;
  cpu.model = "unknown";
  std::set<std::string> flags;
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = Trim(line.substr(0, colon));
    if (key == "model name" && cpu.model == "unknown") cpu.model = Trim(line.substr(colon + 1));
    if (key == "flags" && flags.empty()) {
      std::istringstream words(line.substr(colon + 1));
      for (std::string w; words >> w;) flags.insert(w);
    }
  }
  cpu.cpu_isa = WidestIsa(flags);
  std::set<std::string> built;
#if defined(__AVX512F__)
  built.insert("avx512f");
#endif
#if defined(__AVX512BF16__)
  built.insert("avx512_bf16");
#endif
#if defined(__AVX2__)
  built.insert("avx2");
#endif
#if defined(__FMA__)
  built.insert("fma");
#endif
#if defined(__SSE4_2__)
  built.insert("sse4_2");
#endif
  cpu.build_isa = WidestIsa(built);
  cpu.cores = int(sysconf(_SC_NPROCESSORS_ONLN));
  return cpu;
}

std::string CpuJsonFields(const CpuInfo& cpu) {
  return "\"cpu_model\": \"" + JsonEscaped(cpu.model) + "\", \"cpu_isa\": \"" + cpu.cpu_isa +
         "\", \"build_isa\": \"" + cpu.build_isa + "\", \"cpu_cores\": " + std::to_string(cpu.cores);
}

}  // namespace rqf::bench
