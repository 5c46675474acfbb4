#include "softlab/validate/synthetic_log.h"

#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/random.h"

namespace softlab {

bool LogDegradation::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(lead_s >= 0) || !std::isfinite(lead_s)) {
    why << "the lead must be zero or positive (got " << lead_s << " s)";
  } else if (!(noise_m >= 0) || !std::isfinite(noise_m)) {
    why << "the noise must be zero or positive (got " << noise_m << " m)";
  } else if (!(gap_fraction >= 0 && gap_fraction < 1)) {
    why << "the gap fraction must be in [0, 1) (got " << gap_fraction << ")";
  } else if (gap_frames < 1) {
    why << "a dropout must last at least one frame (got " << gap_frames << ")";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

MocapData MarkerLog(double rate_hz, const std::vector<std::string>& labels,
                    const std::vector<std::vector<Eigen::Vector3d>>& samples, const std::string& description,
                    const std::string& unit) {
  MocapData log;
  log.rate_hz = rate_hz;
  log.format = "trace-csv";  // simulated samples, as a trace from softlab replay
  log.labels = labels;
  log.descriptions.assign(labels.size(), description);
  log.units.assign(labels.size(), unit);
  for (const auto& sample : samples) {
    for (const Eigen::Vector3d& x : sample) log.positions.push_back(x);
  }
  log.residuals_m.assign(log.positions.size(), 0.0);
  return log;
}

MocapData DegradeLog(const MocapData& clean, const LogDegradation& d) {
  std::string error;
  if (!d.IsValid(&error)) throw InputError("log degradation: " + error);
  if (clean.num_frames() == 0 || clean.num_markers() == 0) throw InputError("log degradation: the log is empty");
  MocapData out = clean;
  const int markers = clean.num_markers();
  const int lead = static_cast<int>(std::lround(d.lead_s * clean.rate_hz));
  const int frames = lead + clean.num_frames();
  out.positions.assign(static_cast<size_t>(frames) * markers, Eigen::Vector3d::Zero());
  out.residuals_m.assign(static_cast<size_t>(frames) * markers, 0.0);
  Random random(d.seed);
  for (int f = 0; f < frames; ++f) {
    const int source = std::max(0, f - lead);
    for (int m = 0; m < markers; ++m) {
      Eigen::Vector3d x = clean.at(source, m);
      for (int k = 0; k < 3; ++k) x[k] += d.noise_m * random.Normal();
      out.at(f, m) = x;
    }
  }
  // A dropout starts at each frame with probability fraction / length.
  const double start = d.gap_fraction / d.gap_frames;
  const Eigen::Vector3d gap = Eigen::Vector3d::Constant(NAN);
  for (int m = 0; m < markers; ++m) {
    for (int f = 0; f < frames; ++f) {
      if (random.Uniform() >= start) continue;
      for (int g = f; g < std::min(frames, f + d.gap_frames); ++g) {
        out.at(g, m) = gap;
        out.residuals_m[static_cast<size_t>(g) * markers + m] = NAN;
      }
    }
  }
  return out;
}

}  // namespace softlab
