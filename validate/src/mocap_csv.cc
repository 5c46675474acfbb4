// Text trajectories: Vicon Nexus CSV exports (the Trajectories section),
// softlab's trace.csv, and the plain CSV export of any MocapData.

#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {
namespace {

// The file's lines without BOM and line-end characters.
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    if (end == text.size()) break;
    start = end + 1;
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

std::vector<std::string> Cells(const std::string& line, char delimiter) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == delimiter) {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(cell);
  for (std::string& s : cells) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.pop_back();
    size_t lead = 0;
    while (lead < s.size() && (s[lead] == ' ' || s[lead] == '\t')) ++lead;
    s.erase(0, lead);
  }
  return cells;
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*value);
}

// A CSV cell as written: quoted (RFC 4180) when it holds a delimiter, a quote or a line end.
std::string Quoted(const std::string& cell) {
  if (cell.find_first_of(",;\"\r\n") == std::string::npos) return cell;
  std::string quoted = "\"";
  for (char c : cell) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

// Exporters write marker names as printable text; a control character means a damaged file.
void CheckMarkerName(const std::string& name, const std::string& origin, int line) {
  if (const std::string problem = MarkerNameProblem(name); !problem.empty()) throw InputError(Located(origin, line, problem));
}

// Millimetres with 4 decimals, however large.
std::string FixedMillimetres(double metres) {
  const int length = std::snprintf(nullptr, 0, "%.4f", metres * 1e3);
  std::string cell(static_cast<size_t>(length) + 1, '\0');
  std::snprintf(cell.data(), cell.size(), "%.4f", metres * 1e3);
  cell.pop_back();
  return cell;
}

bool IsBlank(const std::vector<std::string>& cells) {
  for (const std::string& c : cells) {
    if (!c.empty()) return false;
  }
  return true;
}

// The point in cells[column .. column + 2]; NaN (a gap) when any of them is
// empty or missing; a cell that is not a number goes to fail(cell).
template <typename Fail>
Eigen::Vector3d ParsePoint(const std::vector<std::string>& cells, size_t column, Fail fail) {
  Eigen::Vector3d p;
  bool gap = false;
  for (int k = 0; k < 3; ++k) {
    const size_t c = column + k;
    const std::string cell = c < cells.size() ? cells[c] : "";
    if (cell.empty()) {
      gap = true;
    } else if (!ParseNumber(cell, &p[k])) {
      fail(cell);
    }
  }
  return gap ? Eigen::Vector3d::Constant(NAN) : p;
}

}  // namespace

MocapData ParseNexusCsv(const std::string& text, const std::string& origin) {
  const std::vector<std::string> lines = Lines(text);
  // Semicolon exports: the delimiter is whichever the header row uses.
  char delimiter = ',';
  for (const std::string& line : lines) {
    if (line.rfind("Frame;", 0) == 0) delimiter = ';';
    if (line.rfind("Frame,", 0) == 0) break;
  }
  size_t at = 0;
  while (at < lines.size() && AsciiLower(Cells(lines[at], delimiter)[0]) != "trajectories") ++at;
  if (at == lines.size()) {
    throw InputError(Located(origin, 0, "no Trajectories section (a Vicon Nexus CSV export has a line 'Trajectories')"));
  }
  auto line_of = [](size_t index) { return static_cast<int>(index) + 1; };
  auto next = [&](const char* what) {
    ++at;
    if (at >= lines.size()) throw InputError(Located(origin, line_of(at - 1), std::string("the file ends before ") + what));
    return Cells(lines[at], delimiter);
  };
  MocapData data;
  data.format = "nexus-csv";
  const std::vector<std::string> rate = next("the frame rate");
  if (!ParseNumber(rate[0], &data.rate_hz) || !(data.rate_hz > 0)) {
    throw InputError(Located(origin, line_of(at), "the frame rate '" + rate[0] + "' is not a positive number"));
  }
  if (const std::string problem = FrameRateProblem(data.rate_hz); !problem.empty()) {
    throw InputError(Located(origin, line_of(at), problem));
  }
  const std::vector<std::string> names = next("the marker names");
  const size_t names_line = at;
  const std::vector<std::string> header = next("the Frame,Sub Frame,X,Y,Z header");
  if (header.size() < 2 || AsciiLower(header[0]) != "frame") {
    throw InputError(Located(origin, line_of(at), "expected the header 'Frame,Sub Frame,X,Y,Z,...', found '" + lines[at] + "'"));
  }
  const std::vector<std::string> units = next("the units row");
  // Markers: a name over each X column.
  std::vector<size_t> columns;
  for (size_t c = 2; c + 2 < header.size(); c += 3) {
    if (AsciiLower(header[c]) != "x" || AsciiLower(header[c + 1]) != "y" || AsciiLower(header[c + 2]) != "z") break;
    const std::string name = c < names.size() ? names[c] : "";
    if (name.empty()) {
      throw InputError(Located(origin, line_of(names_line), "no marker name above column " + std::to_string(c + 1)));
    }
    CheckMarkerName(name, origin, line_of(names_line));
    data.labels.push_back(name);
    data.descriptions.push_back("");
    const std::string unit = c < units.size() && !units[c].empty() ? units[c] : "mm";
    data.units.push_back(unit);
    columns.push_back(c);
  }
  if (columns.empty()) throw InputError(Located(origin, line_of(at - 1), "no X,Y,Z columns in the Trajectories section"));
  std::vector<double> factor;
  for (const std::string& unit : data.units) factor.push_back(UnitToSi(unit, Dimension::kLength, origin + ": units row"));

  bool first = true;
  while (++at < lines.size()) {
    const std::vector<std::string> cells = Cells(lines[at], delimiter);
    if (IsBlank(cells)) break;  // the section ends
    double frame;
    if (!ParseNumber(cells[0], &frame)) break;  // the next section's name
    if (first && (frame != std::floor(frame) || std::fabs(frame) > 1e9)) {
      throw InputError(Located(origin, line_of(at), "frame number '" + cells[0] + "' is not a whole number"));
    }
    if (first) data.first_frame = static_cast<int>(frame);
    first = false;
    for (size_t m = 0; m < columns.size(); ++m) {
      const Eigen::Vector3d p = ParsePoint(cells, columns[m], [&](const std::string& cell) {
        throw InputError(Located(origin, line_of(at), "cell '" + cell + "' of marker '" + data.labels[m] + "' is not a number"));
      });
      data.positions.push_back(p * factor[m]);
      data.residuals_m.push_back(std::isfinite(p.x()) ? 0.0 : NAN);
    }
  }
  return data;
}

MocapData ParseTraceCsv(const std::string& text, const std::string& origin) {
  const std::vector<std::string> lines = Lines(text);
  if (lines.empty()) throw InputError(Located(origin, 1, "the file is empty"));
  const std::vector<std::string> header = Cells(lines[0], ',');
  if (header[0] != "time_s" || (header.size() - 1) % 3 != 0 || header.size() < 4) {
    throw InputError(Located(origin, 1, "expected the header time_s,<marker>_x,<marker>_y,<marker>_z,..."));
  }
  MocapData data;
  data.format = "trace-csv";
  for (size_t c = 1; c < header.size(); c += 3) {
    const std::string& x = header[c];
    if (x.size() < 3 || x.substr(x.size() - 2) != "_x" || header[c + 1] != x.substr(0, x.size() - 2) + "_y" ||
        header[c + 2] != x.substr(0, x.size() - 2) + "_z") {
      throw InputError(Located(origin, 1, "columns " + std::to_string(c + 1) + "-" + std::to_string(c + 3) +
                                              " must be <marker>_x,<marker>_y,<marker>_z"));
    }
    data.labels.push_back(x.substr(0, x.size() - 2));
    CheckMarkerName(data.labels.back(), origin, 1);
    data.descriptions.push_back("");
    data.units.push_back("m");
  }
  std::vector<double> times;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> cells = Cells(lines[i], ',');
    if (cells.size() != header.size()) {
      throw InputError(Located(origin, static_cast<int>(i) + 1, "has " + std::to_string(cells.size()) + " cells, the header " +
                                                                     std::to_string(header.size())));
    }
    double t;
    if (!ParseNumber(cells[0], &t)) throw InputError(Located(origin, static_cast<int>(i) + 1, "time '" + cells[0] + "' is not a number"));
    times.push_back(t);
    for (size_t c = 1; c < cells.size(); c += 3) {
      const Eigen::Vector3d p = ParsePoint(cells, c, [&](const std::string& cell) {
        throw InputError(Located(origin, static_cast<int>(i) + 1, "cell '" + cell + "' is not a number"));
      });
      data.positions.push_back(p);
      data.residuals_m.push_back(std::isfinite(p.x()) ? 0.0 : NAN);
    }
  }
  if (times.size() < 2) throw InputError(Located(origin, 2, "a trace needs at least two samples"));
  // Uniform sampling: the rate from the mean step, each step within 1e-6 of it.
  const double step = (times.back() - times.front()) / (times.size() - 1);
  if (!(step > 0)) throw InputError(Located(origin, 2, "times must increase"));
  for (size_t i = 1; i < times.size(); ++i) {
    if (std::fabs(times[i] - times[i - 1] - step) > 1e-6 * std::max(1.0, step) + 1e-9) {
      throw InputError(Located(origin, static_cast<int>(i) + 2, "samples must be evenly spaced (step " +
                                                                    FormatNumber(times[i] - times[i - 1]) + " s, mean " +
                                                                    FormatNumber(step) + " s)"));
    }
  }
  data.rate_hz = 1 / step;
  if (const std::string problem = FrameRateProblem(data.rate_hz); !problem.empty()) {
    throw InputError(Located(origin, 2, problem + " (a step of " + FormatNumber(step) + " s)"));
  }
  data.first_frame = 0;
  return data;
}

MocapData ReadMocapFile(const std::string& path) {
  const std::string lower = AsciiLower(path);
  if (lower.size() > 4 && lower.substr(lower.size() - 4) == ".c3d") return ReadC3d(path);
  const std::string text = ReadFileBytes(path);
  if (text.compare(0, 4, "time") == 0) return ParseTraceCsv(text, path);
  if (text.size() > 1 && text[1] == 0x50 && text.size() >= 512) return ParseC3d(text, path);
  return ParseNexusCsv(text, path);
}

std::string MocapCsv(const MocapData& data) {
  std::string out = "frame,time_s";
  for (const std::string& label : data.labels) {
    for (const char* axis : {"_x", "_y", "_z"}) out += "," + Quoted(label + axis);
  }
  out += "\n";
  out.reserve(out.size() + static_cast<size_t>(data.num_frames()) * (24 + 60 * data.num_markers()));
  PreferHugePages(out.data() + out.size(), out.capacity() - out.size());
  for (int f = 0; f < data.num_frames(); ++f) {
    out += std::to_string(data.first_frame + f);
    out += ',';
    AppendNumber(data.time_s(f), &out);
    for (int m = 0; m < data.num_markers(); ++m) {
      const bool gap = data.gap(f, m);
      for (int k = 0; k < 3; ++k) {
        out += ',';
        if (!gap) AppendNumber(data.at(f, m)[k], &out);
      }
    }
    out += '\n';
  }
  return out;
}

std::string NexusCsv(const MocapData& data, const std::string& description) {
  std::string text;
  if (!description.empty()) text += "Description\r\n" + description + "\r\n\r\n";
  text += "Trajectories\r\n" + FormatNumber(data.rate_hz) + "\r\n,";
  for (const std::string& label : data.labels) text += "," + Quoted(label) + ",,";
  text += "\r\nFrame,Sub Frame";
  for (int m = 0; m < data.num_markers(); ++m) text += ",X,Y,Z";
  text += "\r\n,";
  for (int m = 0; m < data.num_markers(); ++m) text += ",mm,mm,mm";
  text += "\r\n";
  for (int f = 0; f < data.num_frames(); ++f) {
    text += std::to_string(data.first_frame + f) + ",0";
    for (int m = 0; m < data.num_markers(); ++m) {
      for (int k = 0; k < 3; ++k) text += "," + (data.gap(f, m) ? std::string() : FixedMillimetres(data.at(f, m)[k]));
    }
    text += "\r\n";
  }
  return text;
}

}  // namespace softlab
