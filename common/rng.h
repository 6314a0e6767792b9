// Rng: a small, fast, explicitly seeded random number generator (xoshiro256**).
//
// Its whole state is four 64-bit words, so it can be checkpointed and restored exactly, and streams for
// agents, environments and updates are derived from one run seed with `Derive(stream)` (EnvPool-style
// `seed + id`, but through SplitMix64 so that neighbouring streams are uncorrelated).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace rqf {

class Rng {
 public:
  using result_type = uint64_t;
  using State = std::array<uint64_t, 4>;

  explicit Rng(uint64_t seed = 0) { Seed(seed); }

  // Re-seeds from one 64-bit number; equal seeds give equal streams.
  void Seed(uint64_t seed) {
    uint64_t x = seed;
    for (auto& word : state_) word = SplitMix64(x);
  }

  // A new generator whose stream depends on this generator's seed state and `stream`, not on how many
  // numbers have been drawn from this one.
  Rng Derive(uint64_t stream) const {
    uint64_t x = state_[0] ^ (state_[3] + 0x9E3779B97F4A7C15ULL * (stream + 1));
    Rng child(SplitMix64(x));
    return child;
  }

  static constexpr uint64_t min() { return 0; }
  static constexpr uint64_t max() { return std::numeric_limits<uint64_t>::max(); }

  uint64_t operator()() { return Next(); }

  uint64_t Next() {
    const uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform in [0, n); REQUIRES: n > 0.
  uint64_t UniformInt(uint64_t n) {
    // Lemire's multiply-shift; the bias is below 2^-64 * n, negligible for replay sizes.
    return static_cast<uint64_t>((static_cast<unsigned __int128>(Next()) * n) >> 64);
  }
  // Standard normal (Box–Muller; one value per call so the state stays a pure function of the draw count).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  const State& state() const { return state_; }
  void set_state(const State& state) { state_ = state; }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix64(uint64_t& x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  State state_{};
};

}  // namespace rqf
