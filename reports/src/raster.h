#pragma once
// Drawing for plots and videos behind an interface, so that OpenCV and its
// image and video codecs are loaded only by a command that writes an image
// or a video: the implementation is the plug-in libsoftlab_opencv.so
// (opencv_plugin.cc, core/plugin.h), opened on first use.

#include <memory>
#include <string>
#include <vector>

namespace softlab::raster {

struct Bgr {  // 0-255 a channel
  double blue, green, red;
};
struct Point {
  int x, y;
};
struct Rect {
  int x, y, width, height;
};
struct TextExtent {
  int width, height, baseline;  // pixels above and below the baseline
};

/// An 8-bit colour image; pixels outside it are clipped.
class Image {
 public:
  virtual ~Image() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  /// `smooth`: anti-aliased.
  virtual void Line(Point a, Point b, Bgr colour, int thickness, bool smooth) = 0;
  virtual void Disc(Point centre, int radius, Bgr colour, bool smooth) = 0;
  /// Outlined 1 pixel wide, or filled.
  virtual void Box(Rect box, Bgr colour, bool filled) = 0;
  virtual void FillConvex(const std::vector<Point>& corners, Bgr colour, bool smooth) = 0;
  /// The closed outline through `corners`, 1 pixel wide, smooth.
  virtual void Outline(const std::vector<Point>& corners, Bgr colour) = 0;
  /// Sans-serif text, smooth, from the left end of its baseline.
  virtual void Text(const std::string& text, Point origin, double scale, Bgr colour, int thickness) = 0;
  /// A view of `box` sharing this image's pixels (drawing on it is clipped
  /// to the box, its origin the box's corner); valid while this image is.
  virtual std::unique_ptr<Image> Region(Rect box) = 0;
  /// A copy turned a quarter counter-clockwise.
  virtual std::unique_ptr<Image> TurnedLeft() const = 0;
  /// Copies `image` (made by the same Backend) with its corner at `corner`; it must fit.
  virtual void Paste(const Image& image, Point corner) = 0;
  /// The image as a PNG file's bytes.
  virtual std::string Png() const = 0;
};

/// A video being written; frames the size it was opened with.
class Video {
 public:
  virtual ~Video() = default;
  virtual void Add(const Image& frame) = 0;
  virtual void Close() = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::unique_ptr<Image> NewImage(int width, int height, Bgr background) const = 0;
  virtual TextExtent MeasureText(const std::string& text, double scale, int thickness) const = 0;
  /// Motion JPEG in AVI; nullptr if it cannot be opened.
  virtual std::unique_ptr<Video> OpenMjpg(const std::string& path, double fps, int width, int height) const = 0;
};

/// The plug-in's backend, opened on first use. InputError naming the
/// plug-in and why when it cannot be opened.
const Backend& Raster();

}  // namespace softlab::raster

/// The plug-in's entry point (its only exported symbol).
extern "C" const softlab::raster::Backend* softlab_opencv_backend();
