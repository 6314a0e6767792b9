#ifndef RQF_TOOLS_BENCH_MEDIAN_H_
#define RQF_TOOLS_BENCH_MEDIAN_H_

#include <algorithm>
#include <vector>

namespace rqf::bench {

// The median of the benches' repeated timings: the middle value, or the mean of the two middle ones for an even
// count; 0 for none.
inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace rqf::bench

#endif  // RQF_TOOLS_BENCH_MEDIAN_H_
