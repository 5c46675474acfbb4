#include "softlab/reports/gait_video.h"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <cmath>

#include "raster.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

std::vector<std::string> VideoStillPaths(const std::string& path, int count) {
  std::string stem = path;
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".avi") == 0) stem.resize(stem.size() - 4);
  std::vector<std::string> paths;
  for (int k = 1; k <= count; ++k) paths.push_back(stem + "_" + std::to_string(k) + ".png");
  return paths;
}

namespace {

using raster::Bgr;
using raster::Image;
using raster::Point;

// World (m) to pixels for one view: horizontal world axis u, vertical v.
struct View {
  raster::Rect area;
  double u0{0}, v0{0}, scale{1};  // world coordinates at the area's left/bottom, px per m
  Point ToPixel(double u, double v) const {
    return {area.x + static_cast<int>(std::lround((u - u0) * scale)),
            area.y + area.height - static_cast<int>(std::lround((v - v0) * scale))};
  }
};

// The 8 corners of a body's box at a pose.
std::vector<Eigen::Vector3d> Corners(const RobotBody& body, const BodyPose& pose) {
  std::vector<Eigen::Vector3d> corners;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d sign((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    corners.push_back(pose.position_m + pose.rotation * (0.5 * body.size_m.cwiseProduct(sign)));
  }
  return corners;
}

// The convex hull of `points`, counter-clockwise on the screen (Andrew's monotone chain).
std::vector<Point> ConvexHull(std::vector<Point> points) {
  if (points.size() < 3) return points;
  std::sort(points.begin(), points.end(), [](Point a, Point b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  auto turn = [](Point o, Point a, Point b) {
    return static_cast<long>(a.x - o.x) * (b.y - o.y) - static_cast<long>(a.y - o.y) * (b.x - o.x);
  };
  std::vector<Point> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // lower chain
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
    while (k >= lower && turn(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

void DrawBodies(const RobotModel& model, const std::vector<BodyPose>& poses, const std::vector<bool>& on,
                const View& view, int u_axis, int v_axis, Image* image) {
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    std::vector<Point> points;
    for (const Eigen::Vector3d& p : Corners(model.bodies[b], poses[b])) points.push_back(view.ToPixel(p[u_axis], p[v_axis]));
    const std::vector<Point> hull = ConvexHull(points);
    image->FillConvex(hull, {200, 170, 120}, true);
    image->Outline(hull, {90, 70, 40});
  }
  for (size_t a = 0; a < model.actuators.size(); ++a) {
    const RobotActuator& actuator = model.actuators[a];
    auto attach = [&](int body, const Eigen::Vector3d& rest) {
      const BodyPose& pose = poses[body];
      const Eigen::Vector3d local = rest - model.bodies[body].center_m;
      const Eigen::Vector3d p = pose.position_m + pose.rotation * local;
      return view.ToPixel(p[u_axis], p[v_axis]);
    };
    image->Line(attach(actuator.body_a, actuator.point_a_m), attach(actuator.body_b, actuator.point_b_m),
                on[a] ? Bgr{40, 40, 230} : Bgr{150, 150, 150}, 3, true);
  }
}

// The frame loop of every replay video: the world box [low, high] laid out as
// a side view (x-z) above a top view (x-y), the ground line, a 10 mm bar and
// the time; `draw(sample, side, top, image)` draws the robot of one sample.
void RenderVideo(const std::string& title, const std::vector<double>& time_s, Eigen::Vector3d low,
                 Eigen::Vector3d high, const GaitVideoOptions& options, const std::string& path,
                 const std::function<void(size_t, const View&, const View&, Image*)>& draw) {
  if (time_s.empty()) throw InputError("cannot write '" + path + "': the trace is empty");
  CheckWritable(path);
  low.z() = std::min(low.z(), 0.0);
  const double margin = 0.02;
  low -= Eigen::Vector3d::Constant(margin);
  high += Eigen::Vector3d::Constant(margin);
  const int width = options.width_px;
  const double scale = (width - 40) / (high.x() - low.x());
  const int side_h = static_cast<int>((high.z() - low.z()) * scale) + 10;
  const int top_h = static_cast<int>((high.y() - low.y()) * scale) + 10;
  const int height = (side_h + top_h + 60 + 1) / 2 * 2;
  const View side{{20, 30, width - 40, side_h}, low.x(), low.z(), scale};
  const View top{{20, 40 + side_h, width - 40, top_h}, low.x(), low.y(), scale};

  const raster::Backend& raster = raster::Raster();
  const std::string temporary = path + ".tmp.avi";
  const std::unique_ptr<raster::Video> writer = raster.OpenMjpg(temporary, options.fps, width, height);
  if (writer == nullptr) throw InputError("cannot write '" + path + "': OpenCV could not open an MJPG writer");
  const double duration = time_s.back();
  const int frames = std::max(1, static_cast<int>(duration / options.speed * options.fps) + 1);
  const std::vector<std::string> still_paths = VideoStillPaths(path, options.stills);
  std::vector<int> still_frames;  // the frame of each still
  for (int k = 0; k < options.stills; ++k) {
    still_frames.push_back(options.stills == 1 ? frames - 1 : static_cast<int>(std::lround(
                                                                  k * (frames - 1.0) / (options.stills - 1))));
  }
  for (const std::string& still : still_paths) CheckWritable(still);
  std::vector<std::string> stills(still_frames.size());  // PNG bytes
  size_t s = 0;
  for (int f = 0; f < frames; ++f) {
    const double t = f * options.speed / options.fps;
    while (s + 1 < time_s.size() && time_s[s + 1] <= t) ++s;
    const std::unique_ptr<Image> image = raster.NewImage(width, height, {255, 255, 255});
    image->Line(side.ToPixel(low.x(), 0), side.ToPixel(high.x(), 0), {60, 60, 60}, 1, false);
    draw(s, side, top, image.get());
    const Point bar = top.ToPixel(low.x() + 0.005, low.y() + 0.004);
    image->Line(bar, {bar.x + static_cast<int>(0.01 * scale), bar.y}, {0, 0, 0}, 2, false);
    image->Text("10 mm", {bar.x, bar.y - 6}, 0.4, {0, 0, 0}, 1);
    char label[128];
    std::snprintf(label, sizeof(label), "%s  t = %.2f s   side (x-z) / top (x-y)", title.c_str(), time_s[s]);
    image->Text(label, {20, 20}, 0.5, {0, 0, 0}, 1);
    writer->Add(*image);
    for (size_t k = 0; k < still_frames.size(); ++k) {
      if (still_frames[k] == f) stills[k] = image->Png();
    }
  }
  writer->Close();
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw InputError("cannot write '" + path + "': rename failed");
  }
  // The stills once the video is in place, each written whole or not at all.
  for (size_t k = 0; k < stills.size(); ++k) WriteFileAtomic(still_paths[k], stills[k]);
}

void DrawMarkers(const std::vector<Eigen::Vector3d>& markers, const View& side, const View& top, Image* image) {
  for (const Eigen::Vector3d& p : markers) {
    image->Disc(side.ToPixel(p.x(), p.z()), 3, {0, 140, 0}, true);
    image->Disc(top.ToPixel(p.x(), p.y()), 3, {0, 140, 0}, true);
  }
}

// A soft body's surface seen along `depth_axis` (the viewer at +infinity for
// the top view, at -y for the side view): triangles facing the viewer, far
// ones first, shaded by how squarely they face it.
void DrawSurface(const Eigen::MatrixX3d& x, const Eigen::MatrixX3i& faces, const View& view, int u_axis, int v_axis,
                 int depth_axis, double toward, Image* image) {
  std::vector<std::pair<double, int>> order;
  std::vector<double> facing(faces.rows());
  for (int f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = x.row(faces(f, 0)), b = x.row(faces(f, 1)), c = x.row(faces(f, 2));
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const double n = normal.norm();
    facing[f] = n > 0 ? toward * normal[depth_axis] / n : 0.0;
    if (facing[f] <= 0) continue;
    order.emplace_back(toward * (a[depth_axis] + b[depth_axis] + c[depth_axis]), f);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [depth, f] : order) {
    std::vector<Point> corners(3);
    for (int k = 0; k < 3; ++k) corners[k] = view.ToPixel(x(faces(f, k), u_axis), x(faces(f, k), v_axis));
    const double shade = 0.55 + 0.45 * facing[f];
    image->FillConvex(corners, {120 * shade + 60, 170 * shade + 40, 200 * shade + 40}, true);
  }
}

}  // namespace

void WriteGaitVideo(const RobotModel& model, const GaitTrace& trace, const GaitVideoOptions& options,
                    const std::string& path) {
  // World extent over the whole trace.
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  for (size_t s = 0; s < trace.bodies.size(); ++s) {
    for (size_t b = 0; b < model.bodies.size(); ++b) {
      for (const Eigen::Vector3d& p : Corners(model.bodies[b], trace.bodies[s][b])) {
        low = low.cwiseMin(p);
        high = high.cwiseMax(p);
      }
    }
  }
  RenderVideo(model.name, trace.time_s, low, high, options, path,
              [&](size_t s, const View& side, const View& top, Image* image) {
                DrawBodies(model, trace.bodies[s], trace.actuators_on[s], side, 0, 2, image);
                DrawBodies(model, trace.bodies[s], trace.actuators_on[s], top, 0, 1, image);
                DrawMarkers(trace.markers[s], side, top, image);
              });
}

void WriteSoftGaitVideo(const SoftRobotModel& model, const SoftSamples& samples, const GaitVideoOptions& options,
                        const std::string& path) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  for (const Eigen::MatrixX3d& x : samples.nodes) {
    low = low.cwiseMin(x.colwise().minCoeff().transpose());
    high = high.cwiseMax(x.colwise().maxCoeff().transpose());
  }
  RenderVideo(model.name, samples.time_s, low, high, options, path,
              [&](size_t s, const View& side, const View& top, Image* image) {
                const Eigen::MatrixX3d& x = samples.nodes[s];
                DrawSurface(x, model.surface, side, 0, 2, 1, -1.0, image);
                DrawSurface(x, model.surface, top, 0, 1, 2, 1.0, image);
                // Muscles between their embedded ends, grey when cold, red when hot.
                for (size_t m = 0; m < model.muscles.size(); ++m) {
                  const Eigen::Vector3d a = model.muscles[m].a.At(x), b = model.muscles[m].b.At(x);
                  const double h = samples.heat[s][m];
                  const Bgr colour{150 * (1 - h) + 30 * h, 150 * (1 - h) + 30 * h, 150 * (1 - h) + 230 * h};
                  image->Line(side.ToPixel(a.x(), a.z()), side.ToPixel(b.x(), b.z()), colour, 2, true);
                  image->Line(top.ToPixel(a.x(), a.y()), top.ToPixel(b.x(), b.y()), colour, 2, true);
                }
                DrawMarkers(samples.markers[s], side, top, image);
              });
}

}  // namespace softlab
