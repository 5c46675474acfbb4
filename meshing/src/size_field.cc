#include "softlab/meshing/size_field.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/units.h"
#include "softlab/meshing/quality.h"

namespace softlab {
namespace {

// Volume per tet of CGAL's meshes at size h, as a multiple of h^3: the
// caterpillar at 2, 3 and 4 mm gave 0.21, 0.18 and 0.14 (its protected
// edges add tets at 4 mm), a 40 mm cube at 8 mm 0.18. CGAL's sizes bound
// circumradii, so its edges are longer than h (a regular tet of edge h has
// 0.118 h^3).
constexpr double kVolumePerTet = 0.18;

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

double Number(const std::string& text, const std::string& what) {
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(value)) throw InputError(what + "'" + text + "' is not a number");
  return value;
}

// "AXIS=VALUE" into its axis and value (m); `where` starts the error.
AxisPlane ParsePlane(const std::string& plane, double metres_per_unit, const std::string& where) {
  if (plane.size() < 3 || plane[1] != '=' || std::string("xyz").find(plane[0]) == std::string::npos) {
    throw InputError(where + "a plane is AXIS=VALUE, AXIS one of x, y, z (got '" + plane + "')");
  }
  return {static_cast<int>(std::string("xyz").find(plane[0])), Number(plane.substr(2), where) * metres_per_unit};
}

}  // namespace

AxisPlane ParseAxisPlane(const std::string& spec, double metres_per_unit, const std::string& what) {
  return ParsePlane(spec, metres_per_unit, what + ": '" + spec + "': ");
}

double SizeRegion::Distance(const Eigen::Vector3d& p) const {
  if (shape == Shape::kPlane) return std::abs(p[axis] - offset_m);
  return (p.cwiseMax(low_m).cwiseMin(high_m) - p).norm();
}

std::string SizeRegion::Describe() const {
  std::ostringstream out;
  if (shape == Shape::kPlane) {
    out << "plane " << "xyz"[axis] << " = " << offset_m * 1e3 << " mm";
  } else {
    out << "box [" << low_m.x() * 1e3 << ", " << low_m.y() * 1e3 << ", " << low_m.z() * 1e3 << "] to ["
        << high_m.x() * 1e3 << ", " << high_m.y() * 1e3 << ", " << high_m.z() * 1e3 << "] mm";
  }
  out << ", " << size_m * 1e3 << " mm, grading " << grading;
  return out.str();
}

bool SizeRegion::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(size_m > 0) || !std::isfinite(size_m)) {
    why << "the size must be positive (got " << size_m << " m)";
  } else if (!(grading >= 0) || !std::isfinite(grading)) {
    why << "the grading must be zero or positive (got " << grading << ")";
  } else if (shape == Shape::kBox && !(low_m.array() <= high_m.array()).all()) {
    why << "the box's first corner must not exceed its second on any axis";
  } else if (shape == Shape::kPlane && (axis < 0 || axis > 2)) {
    why << "the plane's axis must be x, y or z";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

double SizeAt(double base_size_m, const std::vector<SizeRegion>& regions, const Eigen::Vector3d& p) {
  double size = base_size_m;
  for (const SizeRegion& r : regions) size = std::min(size, r.size_m + r.grading * r.Distance(p));
  return size;
}

SizeRegion ParseSizeRegion(const std::string& spec, double metres_per_unit, const std::string& what) {
  const std::string where = what + ": '" + spec + "': ";
  const std::vector<std::string> parts = Split(spec, ':');
  if (parts.size() < 3 || parts.size() > 4) {
    throw InputError(where + "expected box:X0,Y0,Z0,X1,Y1,Z1:SIZE[:GRADING] or plane:AXIS=VALUE:SIZE[:GRADING]");
  }
  SizeRegion r;
  if (parts[0] == "box") {
    r.shape = SizeRegion::Shape::kBox;
    const std::vector<std::string> corners = Split(parts[1], ',');
    if (corners.size() != 6) throw InputError(where + "a box needs six coordinates, X0,Y0,Z0,X1,Y1,Z1");
    for (int k = 0; k < 3; ++k) {
      r.low_m[k] = Number(corners[k], where) * metres_per_unit;
      r.high_m[k] = Number(corners[k + 3], where) * metres_per_unit;
    }
  } else if (parts[0] == "plane") {
    r.shape = SizeRegion::Shape::kPlane;
    const AxisPlane plane = ParsePlane(parts[1], metres_per_unit, where);
    r.axis = plane.axis;
    r.offset_m = plane.value_m;
  } else {
    throw InputError(where + "unknown region '" + parts[0] + "' (expected box or plane)");
  }
  r.size_m = ParseQuantity(parts[2], Dimension::kLength, what);
  if (parts.size() == 4) r.grading = Number(parts[3], where);
  std::string error;
  if (!r.IsValid(&error)) throw InputError(where + error);
  return r;
}

double EstimateTetCount(const SurfaceMesh& surface, double base_size_m, const std::vector<SizeRegion>& regions) {
  const Eigen::Vector3d low = surface.V.colwise().minCoeff().transpose(),
                        high = surface.V.colwise().maxCoeff().transpose();
  // The mean of 1 / h^3 over a 32^3 grid of cell centres of the bounding box.
  constexpr int kCells = 32;
  double sum = 0.0;
  for (int i = 0; i < kCells; ++i) {
    for (int j = 0; j < kCells; ++j) {
      for (int k = 0; k < kCells; ++k) {
        const Eigen::Vector3d f((i + 0.5) / kCells, (j + 0.5) / kCells, (k + 0.5) / kCells);
        const double h = SizeAt(base_size_m, regions, low + f.cwiseProduct(high - low));
        sum += 1.0 / (h * h * h);
      }
    }
  }
  const double mean = sum / (kCells * kCells * kCells);
  return std::abs(EnclosedVolume(surface)) * mean / kVolumePerTet;
}

}  // namespace softlab
