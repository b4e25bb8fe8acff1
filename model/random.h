#pragma once
// Counter-based random numbers, the one random module of avs. Every draw is a pure function of a
// key (a seed and indices: configuration, image, frame, camera, pixel...), so a computation
// draws the same numbers whichever thread evaluates it, and gives the same bytes on 1 or N
// threads. Built on SplitMix64's finaliser; doubles take the top 53 bits.
//   SplitMix64(seed, a, b)      a short stream keyed by two indices (the sweep's Monte Carlo)
//   CounterUniform / Gaussian   one draw keyed by any number of indices (the simulator)
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace avs {

inline constexpr uint64_t kGoldenGamma = 0x9e3779b97f4a7c15ULL;  // SplitMix64's increment

// SplitMix64's output finaliser (Stafford's variant 13).
inline uint64_t SplitMixFinalise(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
// One SplitMix64 step from state x: the output of the generator whose state is x.
inline uint64_t MixBits64(uint64_t x) { return SplitMixFinalise(x + kGoldenGamma); }

// Uniform in [0, 1) from the top 53 bits.
inline double ToUnit(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  SplitMix64(uint64_t seed, uint64_t a, uint64_t b)
      : state_(SplitMixFinalise(SplitMixFinalise(seed) ^ SplitMixFinalise(a + 0x632be59bd9b4e019ULL) ^
                                (b * kGoldenGamma))) {}
  uint64_t Next() {
    const uint64_t x = state_;
    state_ += kGoldenGamma;
    return MixBits64(x);
  }
  // Uniform in [0, 1).
  double Uniform() { return ToUnit(Next()); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal (Box-Muller; one value per call, the pair's second discarded for simplicity).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

// Hash of a seed and any number of indices (stream ids, frame, camera, pixel, sample...).
inline uint64_t CounterHash(uint64_t seed, std::initializer_list<uint64_t> keys) {
  uint64_t h = MixBits64(seed);
  for (uint64_t k : keys) h = MixBits64(h ^ MixBits64(k + 0x632BE59BD9B4E019ull));
  return h;
}

inline double CounterUniform(uint64_t seed, std::initializer_list<uint64_t> keys) {
  return ToUnit(CounterHash(seed, keys));
}

// Standard normal by Box-Muller from two hashes of the key.
inline double CounterGaussian(uint64_t seed, std::initializer_list<uint64_t> keys) {
  const uint64_t h = CounterHash(seed, keys);
  const double u1 = (static_cast<double>(h >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
  const double u2 = ToUnit(MixBits64(h));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace avs
