#pragma once
// A video of a replayed gait, drawn with OpenCV: side view (x-z) above top
// view (x-y), bodies as their boxes, actuators red while on, markers as dots,
// a millimetre scale bar and the time; soft robots as their shaded surface.
// Written by `softlab replay --video`.

#include <string>
#include <vector>

#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/soft_world.h"

namespace softlab {

struct GaitVideoOptions {
  double fps{30.0};       // frames per second of video; the trace is resampled to it
  double speed{1.0};      // playback speed (2 = twice as fast as real time)
  int width_px{960};
  int stills{0};          // also write this many of its frames, evenly spaced from the first to the
                          // last, as PNGs named after the video: gait.avi -> gait_1.png, gait_2.png, ...
};

/// The PNG paths of `count` stills of the video at `path` (its name without
/// .avi, then _1.png, _2.png, ...).
std::vector<std::string> VideoStillPaths(const std::string& path, int count);

/// Writes an MJPG .avi (OpenCV's built-in writer, no codec library needed),
/// atomically. InputError on an unwritable path or an empty trace.
void WriteGaitVideo(const RobotModel& model, const GaitTrace& trace, const GaitVideoOptions& options,
                    const std::string& path);

/// The same video for a soft robot: its surface shaded (side view from -y,
/// top view from above), each muscle a line from grey (cold) to red (hot),
/// markers as dots. InputError on an unwritable path or no samples.
void WriteSoftGaitVideo(const SoftRobotModel& model, const SoftSamples& samples, const GaitVideoOptions& options,
                        const std::string& path);

}  // namespace softlab
