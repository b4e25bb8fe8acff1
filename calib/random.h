#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, stream, indices), so a
// simulation gives the same bytes whatever the thread count or the order of the work.
// SplitMix64's finaliser mixes the key (MixBits64); doubles take the top 53 bits. model/random.h's
// SplitMix64 keys a stream by two indices; a pixel sample here needs five.
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace avs::calib {

inline uint64_t MixBits64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Hash of a seed and any number of indices (stream ids, frame, camera, pixel, sample...).
inline uint64_t CounterHash(uint64_t seed, std::initializer_list<uint64_t> keys) {
  uint64_t h = MixBits64(seed);
  for (uint64_t k : keys) h = MixBits64(h ^ MixBits64(k + 0x632BE59BD9B4E019ull));
  return h;
}

// Uniform in [0, 1).
inline double ToUnit(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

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

// Stream ids, so that draws for different purposes never share a key.
enum RandomStream : uint64_t {
  kStreamLinkErrors = 1,
  kStreamMounts = 2,
  kStreamCandidates = 3,
  kStreamEncoder = 4,
  kStreamJitter = 5,
  kStreamNoise = 6,
  kStreamLighting = 7,
};

}  // namespace avs::calib
