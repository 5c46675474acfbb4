#include "softlab/core/random.h"

#include <cmath>
#include <cstdio>

#include "softlab/core/error.h"

namespace softlab {
namespace {

uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t SplitMix64(uint64_t* x) {
  uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

Random::Random(uint64_t seed) {
  for (uint64_t& word : s_) word = SplitMix64(&seed);
}

uint64_t Random::Next() {
  const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Random::Uniform() { return (Next() >> 11) * 0x1.0p-53; }

double Random::Uniform(double low, double high) { return low + (high - low) * Uniform(); }

int Random::UniformInt(int count) {
  // Rejection keeps every value equally likely.
  const uint64_t n = static_cast<uint64_t>(count);
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x;
  do {
    x = Next();
  } while (x >= limit);
  return static_cast<int>(x % n);
}

double Random::Normal() {
  const double u1 = 1.0 - Uniform();  // (0, 1]
  const double u2 = Uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

std::array<std::string, 4> Random::SaveState() const {
  std::array<std::string, 4> words;
  for (int i = 0; i < 4; ++i) {
    char text[17];
    std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(s_[i]));
    words[i] = text;
  }
  return words;
}

void Random::LoadState(const std::array<std::string, 4>& words) {
  std::array<uint64_t, 4> s{};
  for (int i = 0; i < 4; ++i) {
    if (words[i].size() != 16 || words[i].find_first_not_of("0123456789abcdef") != std::string::npos) {
      throw InputError("random state word '" + words[i] + "' is not 16 lower-case hex digits");
    }
    s[i] = std::stoull(words[i], nullptr, 16);
  }
  if ((s[0] | s[1] | s[2] | s[3]) == 0) throw InputError("random state must not be all zero");
  s_ = s;
}

}  // namespace softlab
