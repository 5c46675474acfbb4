#pragma once
// Motion-capture trajectories as softlab holds them, whatever file they came
// from (C3D, Vicon Nexus CSV, softlab's own trace.csv): marker positions in
// metres, frame by frame, with gaps as NaN. Read by `softlab mocap` and
// `softlab validate`; written as C3D and CSV.

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace softlab {

struct MocapData {
  double rate_hz{100.0};                  // frames per second
  int first_frame{1};                     // number of the first frame (C3D counts from 1)
  std::vector<std::string> labels;        // #markers
  std::vector<std::string> descriptions;  // #markers (may be empty strings)
  std::vector<std::string> units;         // #markers: the unit each marker was stored in ("mm", "m", ...)
  std::vector<Eigen::Vector3d> positions; // #frames x #markers, row-major, metres; NaN = gap
  std::vector<double> residuals_m;        // #frames x #markers; NaN for gaps, 0 when the file has none
  // Where it came from.
  std::string format;                     // "c3d", "nexus-csv", "trace-csv"
  std::string processor;                  // C3D: "intel", "dec", "mips"
  bool floating_point{false};             // C3D: float (true) or scaled integer data
  double point_scale{1.0};                // C3D: POINT:SCALE as stored
  int analog_channels{0};                 // C3D: analog channels (read, not kept)
  double analog_rate_hz{0.0};

  int frames_without_points{0};           // frame count of a file with no points (analog only)
  int promised_frames{-1};                // C3D: frames the file promised when it holds fewer (-1: as many as it holds)
  std::vector<std::string> warnings;      // what the reader accepted but a user should know, one line each

  int num_markers() const { return static_cast<int>(labels.size()); }
  int num_frames() const {
    return labels.empty() ? frames_without_points : static_cast<int>(positions.size() / labels.size());
  }
  const Eigen::Vector3d& at(int frame, int marker) const { return positions[frame * labels.size() + marker]; }
  Eigen::Vector3d& at(int frame, int marker) { return positions[frame * labels.size() + marker]; }
  bool gap(int frame, int marker) const { return !std::isfinite(at(frame, marker).x()); }
  /// Gapped frames of one marker.
  int CountGaps(int marker) const;
  /// Time of frame i (s), frame 0 at t = 0.
  double time_s(int frame) const { return frame / rate_hz; }
};

/// Frame rates every motion-capture reader accepts, in Hz: one frame in 1000 s
/// to a million a second (C3D stores the rate as a float32).
constexpr double kMinFrameRateHz = 1e-3;
constexpr double kMaxFrameRateHz = 1e6;

/// Empty when `rate_hz` is within [kMinFrameRateHz, kMaxFrameRateHz], else
/// what is wrong with it ("the frame rate 1e+113 Hz is not within 0.001 Hz to 1e+06 Hz").
std::string FrameRateProblem(double rate_hz);

/// Empty when `name` can be a marker name in every format softlab reads and
/// writes, else what is wrong with it: control characters are refused.
std::string MarkerNameProblem(const std::string& name);

enum class C3dProcessor { kIntel, kDec, kMips };

struct C3dWriteOptions {
  C3dProcessor processor{C3dProcessor::kIntel};
  bool floating_point{true};
  std::string units{"mm"};   // "mm" or "m": what the stored numbers mean
};

/// Reads a C3D file. Throws InputError "path: offset N: what" for truncated or
/// inconsistent files; sizes from the header and parameters are checked
/// against the file's length before anything is allocated.
MocapData ReadC3d(const std::string& path);

/// Writes C3D (header, POINT and ANALOG groups, point data), atomically.
/// Integer data use a POINT:SCALE that fits the largest coordinate in 16 bits.
void WriteC3d(const MocapData& data, const C3dWriteOptions& options, const std::string& path);

/// The file's bytes as WriteC3d would write them.
std::string C3dBytes(const MocapData& data, const C3dWriteOptions& options);

/// Parses C3D bytes; `origin` names them in errors.
MocapData ParseC3d(const std::string& bytes, const std::string& origin);

}  // namespace softlab
