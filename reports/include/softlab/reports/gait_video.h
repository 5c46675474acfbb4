#pragma once
// A video of a replayed gait, drawn with OpenCV: side view (x-z) above top
// view (x-y), bodies as their boxes, actuators red while on, markers as dots,
// a millimetre scale bar and the time. Written by `softlab replay --video`.

#include <string>

#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"

namespace softlab {

struct GaitVideoOptions {
  double fps{30.0};       // frames per second of video; the trace is resampled to it
  double speed{1.0};      // playback speed (2 = twice as fast as real time)
  int width_px{960};
};

/// Writes an MJPG .avi (OpenCV's built-in writer, no codec library needed),
/// atomically. InputError on an unwritable path or an empty trace.
void WriteGaitVideo(const RobotModel& model, const GaitTrace& trace, const GaitVideoOptions& options,
                    const std::string& path);

}  // namespace softlab
