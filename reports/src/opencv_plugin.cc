// libsoftlab_opencv.so: raster.h's images and videos drawn and encoded by
// OpenCV. Its one exported symbol is softlab_opencv_backend.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "raster.h"

namespace softlab::raster {
namespace {

const int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar Colour(Bgr c) { return cv::Scalar(c.blue, c.green, c.red); }
cv::Point ToCv(Point p) { return cv::Point(p.x, p.y); }
std::vector<cv::Point> ToCv(const std::vector<Point>& points) {
  std::vector<cv::Point> out;
  out.reserve(points.size());
  for (const Point& p : points) out.push_back(ToCv(p));
  return out;
}

class OpenCvImage final : public Image {
 public:
  explicit OpenCvImage(cv::Mat pixels) : pixels_(std::move(pixels)) {}
  int width() const override { return pixels_.cols; }
  int height() const override { return pixels_.rows; }
  void Line(Point a, Point b, Bgr colour, int thickness, bool smooth) override {
    cv::line(pixels_, ToCv(a), ToCv(b), Colour(colour), thickness, smooth ? cv::LINE_AA : cv::LINE_8);
  }
  void Disc(Point centre, int radius, Bgr colour, bool smooth) override {
    cv::circle(pixels_, ToCv(centre), radius, Colour(colour), cv::FILLED, smooth ? cv::LINE_AA : cv::LINE_8);
  }
  void Box(Rect box, Bgr colour, bool filled) override {
    cv::rectangle(pixels_, cv::Rect(box.x, box.y, box.width, box.height), Colour(colour), filled ? cv::FILLED : 1);
  }
  void FillConvex(const std::vector<Point>& corners, Bgr colour, bool smooth) override {
    cv::fillConvexPoly(pixels_, ToCv(corners), Colour(colour), smooth ? cv::LINE_AA : cv::LINE_8);
  }
  void Outline(const std::vector<Point>& corners, Bgr colour) override {
    cv::polylines(pixels_, ToCv(corners), true, Colour(colour), 1, cv::LINE_AA);
  }
  void Text(const std::string& text, Point origin, double scale, Bgr colour, int thickness) override {
    cv::putText(pixels_, text, ToCv(origin), kFont, scale, Colour(colour), thickness, cv::LINE_AA);
  }
  std::unique_ptr<Image> Region(Rect box) override {
    return std::make_unique<OpenCvImage>(pixels_(cv::Rect(box.x, box.y, box.width, box.height)));
  }
  std::unique_ptr<Image> TurnedLeft() const override {
    cv::Mat turned;
    cv::rotate(pixels_, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    return std::make_unique<OpenCvImage>(turned);
  }
  void Paste(const Image& image, Point corner) override {
    const cv::Mat& from = static_cast<const OpenCvImage&>(image).pixels_;
    from.copyTo(pixels_(cv::Rect(corner.x, corner.y, from.cols, from.rows)));
  }
  std::string Png() const override {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", pixels_, png)) throw std::runtime_error("OpenCV could not encode a PNG");
    return std::string(png.begin(), png.end());
  }
  const cv::Mat& pixels() const { return pixels_; }

 private:
  cv::Mat pixels_;
};

class OpenCvVideo final : public Video {
 public:
  OpenCvVideo(const std::string& path, double fps, int width, int height)
      : writer_(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(width, height)) {}
  bool opened() const { return writer_.isOpened(); }
  void Add(const Image& frame) override { writer_.write(static_cast<const OpenCvImage&>(frame).pixels()); }
  void Close() override { writer_.release(); }

 private:
  cv::VideoWriter writer_;
};

class OpenCvBackend final : public Backend {
 public:
  std::unique_ptr<Image> NewImage(int width, int height, Bgr background) const override {
    return std::make_unique<OpenCvImage>(cv::Mat(height, width, CV_8UC3, Colour(background)));
  }
  TextExtent MeasureText(const std::string& text, double scale, int thickness) const override {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
    return {size.width, size.height, baseline};
  }
  std::unique_ptr<Video> OpenMjpg(const std::string& path, double fps, int width, int height) const override {
    auto video = std::make_unique<OpenCvVideo>(path, fps, width, height);
    if (!video->opened()) return nullptr;
    return video;
  }
};

}  // namespace
}  // namespace softlab::raster

extern "C" __attribute__((visibility("default"))) const softlab::raster::Backend* softlab_opencv_backend() {
  static const softlab::raster::OpenCvBackend backend;
  return &backend;
}
