#pragma once
// What a motion-capture system does to a clean trajectory: the recording
// starts before the robot does, every coordinate carries sensor noise, and
// markers drop out for a few frames at a time. softlab ships no real robot
// data, so `softlab synthesize mocap` makes its stand-in logs this way from
// a perturbed robot; the demo and the tests validate against them.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "softlab/validate/mocap.h"

namespace softlab {

struct LogDegradation {
  double lead_s{0.5};          // the recording starts this long before the run: the first frame repeated
  double noise_m{0.0005};      // Gaussian noise, standard deviation per coordinate (m)
  double gap_fraction{0.02};   // expected fraction of each marker's frames lost
  int gap_frames{10};          // frames lost per dropout
  uint64_t seed{1};

  bool IsValid(std::string* error) const;
};

/// Marker samples (#samples x #labels, m) taken at `rate_hz` as a log: each
/// marker named by `labels`, described by `description` and to be written in
/// `unit` ("m" or "mm"); no residuals.
MocapData MarkerLog(double rate_hz, const std::vector<std::string>& labels,
                    const std::vector<std::vector<Eigen::Vector3d>>& samples, const std::string& description = "",
                    const std::string& unit = "m");

/// `clean` as a motion-capture system would have recorded it: `lead_s` of
/// the first frame prepended, noise on every coordinate, dropouts (NaN) of
/// `gap_frames` starting at random frames so that about `gap_fraction` of
/// each marker's frames are lost. Deterministic in the seed (core/random.h:
/// the same stream on every platform).
MocapData DegradeLog(const MocapData& clean, const LogDegradation& degradation);

}  // namespace softlab
