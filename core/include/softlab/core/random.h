#pragma once
// softlab's random numbers (the genetic algorithm, synthetic data): xoshiro256** (Blackman and
// Vigna, 2018) seeded with splitmix64, and the few distributions they use,
// written out so that a seed gives the same stream on every compiler and
// platform (std:: distributions are implementation-defined), and so that the
// whole state fits in a checkpoint as four 64-bit words.

#include <array>
#include <cstdint>
#include <string>

namespace softlab {

class Random {
 public:
  explicit Random(uint64_t seed = 1);

  uint64_t Next();                  // 64 random bits
  double Uniform();                 // [0, 1), 53 bits
  double Uniform(double low, double high);
  int UniformInt(int count);        // [0, count), unbiased
  double Normal();                  // standard normal (Box-Muller, no cached second value)

  /// The state as four 16-digit hex words, and back (InputError on bad text).
  std::array<std::string, 4> SaveState() const;
  void LoadState(const std::array<std::string, 4>& words);

 private:
  std::array<uint64_t, 4> s_;
};

}  // namespace softlab
