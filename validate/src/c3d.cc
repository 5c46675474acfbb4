// C3D, from the format's specification (c3d.org): 512-byte blocks; a header
// block; a parameter section of groups and parameters; then the frames, each
// #points x (X, Y, Z, residual word) followed by the analog samples, stored as
// scaled 16-bit integers (POINT:SCALE > 0) or floats (POINT:SCALE < 0) in the
// byte order and float format of the processor that wrote it: Intel (little
// endian, IEEE), DEC (little endian, VAX F floats) or MIPS (big endian, IEEE).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/validate/mocap.h"

namespace softlab {
namespace {

constexpr int kBlock = 512;
constexpr int kProcessorBase = 83;  // processor byte = 83 + (1 Intel, 2 DEC, 3 MIPS)

// Decodes the numbers of one processor type.
class Decoder {
 public:
  explicit Decoder(C3dProcessor processor) : processor_(processor) {}

  int16_t I16(const uint8_t* p) const { return static_cast<int16_t>(U16(p)); }
  uint16_t U16(const uint8_t* p) const {
    return processor_ == C3dProcessor::kMips ? static_cast<uint16_t>(p[0] << 8 | p[1])
                                             : static_cast<uint16_t>(p[1] << 8 | p[0]);
  }
  float F32(const uint8_t* p) const {
    uint8_t ieee[4] = {0, 0, 0, 0};
    switch (processor_) {
      case C3dProcessor::kIntel:
        std::memcpy(ieee, p, 4);
        break;
      case C3dProcessor::kMips:
        for (int i = 0; i < 4; ++i) ieee[i] = p[3 - i];
        break;
      case C3dProcessor::kDec:
        // VAX F: the 16-bit words swapped relative to IEEE, exponent bias 128
        // and a 0.1f mantissa: IEEE of the swapped words, divided by 4.
        if (p[0] == 0 && p[1] == 0) return 0.0f;  // VAX zero (exponent 0)
        ieee[0] = p[2];
        ieee[1] = p[3];
        ieee[2] = p[0];
        ieee[3] = p[1];
        break;
    }
    float value;
    std::memcpy(&value, ieee, 4);
    return processor_ == C3dProcessor::kDec ? value / 4 : value;
  }

 private:
  C3dProcessor processor_;
};

// Encodes numbers for one processor type (the writer).
class Encoder {
 public:
  explicit Encoder(C3dProcessor processor) : processor_(processor) {}
  void I16(int16_t value, std::string* out) const { U16(static_cast<uint16_t>(value), out); }
  void U16(uint16_t value, std::string* out) const {
    const char lo = static_cast<char>(value & 0xff), hi = static_cast<char>(value >> 8);
    if (processor_ == C3dProcessor::kMips) {
      *out += hi;
      *out += lo;
    } else {
      *out += lo;
      *out += hi;
    }
  }
  void F32(float value, std::string* out) const {
    uint8_t ieee[4];
    if (processor_ == C3dProcessor::kDec) value *= 4;
    std::memcpy(ieee, &value, 4);
    switch (processor_) {
      case C3dProcessor::kIntel:
        out->append(reinterpret_cast<const char*>(ieee), 4);
        break;
      case C3dProcessor::kMips:
        for (int i = 3; i >= 0; --i) *out += static_cast<char>(ieee[i]);
        break;
      case C3dProcessor::kDec:
        if (value == 0) {
          out->append(4, '\0');
          break;
        }
        *out += static_cast<char>(ieee[2]);
        *out += static_cast<char>(ieee[3]);
        *out += static_cast<char>(ieee[0]);
        *out += static_cast<char>(ieee[1]);
        break;
    }
  }

 private:
  C3dProcessor processor_;
};

const char* ProcessorName(C3dProcessor processor) {
  switch (processor) {
    case C3dProcessor::kIntel:
      return "intel";
    case C3dProcessor::kDec:
      return "dec";
    case C3dProcessor::kMips:
      return "mips";
  }
  return "?";
}

struct Parameter {
  int type{0};                // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  const uint8_t* data{nullptr};
  size_t count() const {
    size_t n = 1;
    for (int d : dims) n *= static_cast<size_t>(d);
    return n;
  }
};

class C3dReader {
 public:
  C3dReader(const std::string& bytes, const std::string& origin)
      : bytes_(reinterpret_cast<const uint8_t*>(bytes.data())), size_(bytes.size()), origin_(origin) {}

  MocapData Read() {
    Need(0, kBlock, "the header block");
    const int parameter_block = bytes_[0];
    if (parameter_block < 1) Fail(0, "the first byte (parameter block " + std::to_string(parameter_block) + ") must be at least 1");
    if (bytes_[1] != 0x50) Fail(1, "not a C3D file (second byte is " + std::to_string(bytes_[1]) + ", not 80)");
    const size_t parameter_start = static_cast<size_t>(parameter_block - 1) * kBlock;
    Need(parameter_start, 4, "the parameter section's first 4 bytes");
    const int processor_byte = bytes_[parameter_start + 3] - kProcessorBase;
    if (processor_byte < 1 || processor_byte > 3) {
      Fail(parameter_start + 3, "unknown processor type " + std::to_string(bytes_[parameter_start + 3]) +
                                    " (84 Intel, 85 DEC, 86 MIPS)");
    }
    const C3dProcessor processor = static_cast<C3dProcessor>(processor_byte - 1);
    const Decoder d(processor);
    const int parameter_blocks = bytes_[parameter_start + 2];
    ReadParameters(d, parameter_start, parameter_blocks);

    MocapData data;
    data.format = "c3d";
    data.processor = ProcessorName(processor);
    // The header's copies, overridden by the parameters where present.
    int points = d.U16(bytes_ + 2);
    const int analog_per_frame = d.U16(bytes_ + 4);
    const int first = d.U16(bytes_ + 6), last = d.U16(bytes_ + 8);
    float scale = d.F32(bytes_ + 12);
    const int header_data_block = d.U16(bytes_ + 16);
    float rate = d.F32(bytes_ + 20);
    long frames = last >= first ? last - first + 1 : 0;
    if (Has("POINT", "USED")) points = static_cast<uint16_t>(Integer(d, "POINT", "USED"));
    if (Has("POINT", "SCALE")) scale = static_cast<float>(Real(d, "POINT", "SCALE"));
    if (Has("POINT", "RATE")) rate = static_cast<float>(Real(d, "POINT", "RATE"));
    if (Has("POINT", "FRAMES")) {
      const Parameter& p = params_.at("POINT:FRAMES");
      // An int16 past 32767 is read unsigned; long trials store a float.
      if (p.type == 4) {
        const double stored = Real(d, "POINT", "FRAMES");
        if (!(stored >= 0 && stored <= 1e9)) {
          Fail(p.data - bytes_, "POINT:FRAMES is " + FormatNumber(stored) + ", not a frame count (0 to 1e9)");
        }
        frames = std::lround(stored);
      } else {
        frames = static_cast<uint16_t>(Integer(d, "POINT", "FRAMES"));
      }
    }
    // A long trial: more than 65535 frames fit neither the header's 16-bit
    // frame numbers nor an int16 POINT:FRAMES. TRIAL:ACTUAL_START_FIELD and
    // ACTUAL_END_FIELD hold 32-bit frame numbers as two 16-bit words, low
    // first; POINT:LONG_FRAMES a float count. Read only when the 16-bit
    // counts are full, so that short files read as their header says.
    if (frames >= 65535 || last == 65535) {
      auto words = [&](const char* name) -> long {
        const auto found = params_.find(std::string("TRIAL:") + name);
        if (found == params_.end() || found->second.type != 2 || found->second.count() != 2) return -1;
        return static_cast<long>(d.U16(found->second.data)) + 65536L * d.U16(found->second.data + 2);
      };
      const long start = words("ACTUAL_START_FIELD"), end = words("ACTUAL_END_FIELD");
      long long_frames = start >= 0 && end >= start ? end - start + 1 : -1;
      if (long_frames < 0 && Has("POINT", "LONG_FRAMES")) {
        const double stored = Real(d, "POINT", "LONG_FRAMES");
        if (stored >= 0 && stored <= 1e9) long_frames = std::lround(stored);
      }
      if (long_frames > frames) frames = long_frames;
    }
    if (const std::string problem = FrameRateProblem(rate); !problem.empty()) Fail(20, "POINT:RATE: " + problem);
    // The data's first block: POINT:DATA_START when it points into the file
    // (or to its end, for a file without frame data), else the header's (some
    // writers leave one of them 0).
    const size_t blocks = size_ / kBlock + 1;
    auto valid_block = [&](int block) {
      return block >= 1 && static_cast<size_t>(block - 1) * kBlock <= size_;
    };
    const int parameter_data_block =
        Has("POINT", "DATA_START") ? static_cast<uint16_t>(Integer(d, "POINT", "DATA_START")) : -1;
    int data_block = header_data_block;
    if (valid_block(parameter_data_block)) {
      data_block = parameter_data_block;
    } else if (!valid_block(header_data_block)) {
      Fail(16, "the data start block is " + std::to_string(header_data_block) + " in the header and " +
                   (parameter_data_block < 0 ? std::string("missing") : std::to_string(parameter_data_block)) +
                   " in POINT:DATA_START; one of them must be a block of the file (1 to " + std::to_string(blocks) +
                   ")");
    }
    data.rate_hz = rate;
    data.first_frame = first;
    data.point_scale = scale;
    data.floating_point = scale < 0;
    if (Has("ANALOG", "USED")) data.analog_channels = Integer(d, "ANALOG", "USED");
    if (Has("ANALOG", "RATE")) data.analog_rate_hz = Real(d, "ANALOG", "RATE");

    // Everything the frames need must be in the file before anything is
    // allocated. A file that ends before the frames it promises (as some
    // exports do) is read to its last whole frame, with a warning; one that
    // holds none of them is refused.
    const size_t word = data.floating_point ? 4 : 2;
    const size_t per_frame = (static_cast<size_t>(points) * 4 + analog_per_frame) * word;
    const size_t data_start = static_cast<size_t>(data_block - 1) * kBlock;
    size_t available = data_start > size_ || per_frame == 0 ? 0 : (size_ - data_start) / per_frame;
    if (per_frame > 0 && static_cast<size_t>(frames) > available) {
      // Frames of zero bytes in the last block are its padding, not data.
      const size_t last_block = (size_ - 1) / kBlock * kBlock;
      while (available > 0) {
        const uint8_t* frame = bytes_ + data_start + (available - 1) * per_frame;
        if (static_cast<size_t>(frame - bytes_) < last_block || std::any_of(frame, frame + per_frame, [](uint8_t b) {
              return b != 0;
            })) {
          break;
        }
        --available;
      }
      const std::string promise = std::to_string(frames) + " frames of " + std::to_string(points) + " points and " +
                                  std::to_string(analog_per_frame) + " analog samples need " +
                                  std::to_string(frames * per_frame) + " bytes from block " +
                                  std::to_string(data_block) + ", the file has " +
                                  std::to_string(data_start > size_ ? 0 : size_ - data_start);
      if (available == 0) Fail(data_start, promise + ": not one whole frame");
      data.promised_frames = static_cast<int>(std::min<long>(frames, std::numeric_limits<int>::max()));
      data.warnings.push_back("the file holds " + std::to_string(available) + " whole frames of the " +
                              std::to_string(frames) + " its header and parameters promise; read " +
                              std::to_string(available));
      frames = static_cast<long>(available);
    }

    data.labels = Strings("POINT", "LABELS", points);
    data.descriptions = Strings("POINT", "DESCRIPTIONS", points);
    for (int i = 0; i < points; ++i) {
      if (data.labels[i].empty()) data.labels[i] = "point" + std::to_string(i + 1);
      if (const std::string problem = MarkerNameProblem(data.labels[i]); !problem.empty()) {
        Fail(params_.at("POINT:LABELS").data - bytes_, "POINT:LABELS: " + problem);
      }
    }
    // POINT:UNITS: one for all, one per marker, or missing (metres).
    std::vector<std::string> units = Strings("POINT", "UNITS", -1);
    data.units.assign(points, units.empty() || units[0].empty() ? "m" : units[0]);
    if (static_cast<int>(units.size()) == points && points > 1) data.units = units;
    std::vector<double> factor(points);
    for (int i = 0; i < points; ++i) factor[i] = UnitFactor(data.units[i]);

    const double magnitude = std::fabs(scale);
    if (points == 0) data.frames_without_points = static_cast<int>(frames);
    // Filled in order, a gap as NaN, each buffer's pages asked large first.
    const size_t count = static_cast<size_t>(frames) * points;
    data.positions.reserve(count);
    data.residuals_m.reserve(count);
    PreferHugePages(data.positions.data(), count * sizeof(Eigen::Vector3d));
    PreferHugePages(data.residuals_m.data(), count * sizeof(double));
    for (long f = 0; f < frames; ++f) {
      const uint8_t* frame = bytes_ + data_start + f * per_frame;
      for (int i = 0; i < points; ++i) {
        const uint8_t* p = frame + static_cast<size_t>(i) * 4 * word;
        double xyz[3];
        int residual_word;
        if (data.floating_point) {
          for (int k = 0; k < 3; ++k) xyz[k] = d.F32(p + 4 * k);
          const float r = d.F32(p + 12);
          // The int16 the float stands for; NaN or out of range marks the point invalid.
          residual_word = r >= -32768.0f && r < 32768.0f ? static_cast<int16_t>(r) : -1;
        } else {
          for (int k = 0; k < 3; ++k) xyz[k] = d.I16(p + 2 * k) * magnitude;
          residual_word = d.I16(p + 6);
        }
        // A negative residual word marks a gap; its low byte is the residual in units of the scale.
        // A NaN or infinite coordinate is no measurement either: a gap too.
        const Eigen::Vector3d position = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) * factor[i];
        if (residual_word < 0 || !position.allFinite()) {
          data.positions.push_back(Eigen::Vector3d::Constant(NAN));
          data.residuals_m.push_back(NAN);
        } else {
          data.positions.push_back(position);
          data.residuals_m.push_back((residual_word & 0xff) * magnitude * factor[i]);
        }
      }
    }
    return data;
  }

 private:
  [[noreturn]] void Fail(size_t offset, const std::string& what) const {
    throw InputError(origin_ + ": offset " + std::to_string(offset) + ": " + what);
  }
  void Need(size_t offset, size_t length, const std::string& what) const {
    if (offset > size_ || length > size_ - offset) {
      Fail(offset, "the file ends (" + std::to_string(size_) + " bytes) before " + what);
    }
  }

  double UnitFactor(std::string unit) const {
    for (char& c : unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (unit == "mm") return 1e-3;
    if (unit == "cm") return 1e-2;
    if (unit == "m" || unit.empty()) return 1.0;
    if (unit == "in") return 0.0254;
    throw InputError(origin_ + ": POINT:UNITS '" + unit + "' is not mm, cm, m or in");
  }

  // Walks the group and parameter records. Group names come from their own
  // records (negative id); parameters are keyed "GROUP:NAME".
  void ReadParameters(const Decoder& d, size_t start, int blocks) {
    const size_t end = std::min(size_, start + static_cast<size_t>(std::max(blocks, 1)) * kBlock);
    std::map<int, std::string> groups;
    struct Pending {
      int group;
      std::string name;
      Parameter parameter;
    };
    std::vector<Pending> pending;
    size_t at = start + 4;
    while (at + 2 <= end) {
      const int name_length = std::abs(static_cast<int8_t>(bytes_[at]));
      const int id = static_cast<int8_t>(bytes_[at + 1]);
      if (name_length == 0 || id == 0) break;
      Need(at, 2 + name_length + 2, "the record's name and offset");
      std::string name(reinterpret_cast<const char*>(bytes_ + at + 2), name_length);
      for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      const size_t offset_at = at + 2 + name_length;
      const int next = d.U16(bytes_ + offset_at);
      if (id < 0) {
        groups[-id] = name;
      } else {
        size_t p = offset_at + 2;
        Need(p, 2, "parameter " + name + "'s type");
        Parameter parameter;
        parameter.type = static_cast<int8_t>(bytes_[p]);
        const int num_dims = bytes_[p + 1];
        if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4) {
          Fail(p, "parameter " + name + " has type " + std::to_string(parameter.type) + " (-1, 1, 2 or 4)");
        }
        Need(p + 2, num_dims, "parameter " + name + "'s dimensions");
        for (int k = 0; k < num_dims; ++k) parameter.dims.push_back(bytes_[p + 2 + k]);
        p += 2 + num_dims;
        Need(p, parameter.count() * std::abs(parameter.type), "parameter " + name + "'s data");
        parameter.data = bytes_ + p;
        pending.push_back({id, name, parameter});
      }
      if (next == 0) break;
      at = offset_at + next;
    }
    for (const Pending& p : pending) {
      const auto group = groups.find(p.group);
      params_[(group == groups.end() ? "?" : group->second) + ":" + p.name] = p.parameter;
    }
  }

  bool Has(const std::string& group, const std::string& name) const { return params_.count(group + ":" + name) > 0; }

  const Parameter& Get(const std::string& group, const std::string& name) const {
    const auto it = params_.find(group + ":" + name);
    if (it == params_.end()) throw InputError(origin_ + ": parameter " + group + ":" + name + " is missing");
    if (it->second.count() == 0) throw InputError(origin_ + ": parameter " + group + ":" + name + " is empty");
    return it->second;
  }

  int Integer(const Decoder& d, const std::string& group, const std::string& name) const {
    const Parameter& p = Get(group, name);
    if (p.type == 2) return d.I16(p.data);
    if (p.type == 1) return static_cast<int8_t>(p.data[0]);
    if (p.type == 4) return static_cast<int>(std::lround(d.F32(p.data)));
    throw InputError(origin_ + ": parameter " + group + ":" + name + " is text, a number was expected");
  }

  double Real(const Decoder& d, const std::string& group, const std::string& name) const {
    const Parameter& p = Get(group, name);
    if (p.type == 4) return d.F32(p.data);
    return Integer(d, group, name);
  }

  // A character parameter [length, count] (also LABELS2, LABELS3, ... for
  // more than 255 entries), trailing blanks removed: exactly `count` entries
  // (padded with ""), or all there are when count < 0.
  std::vector<std::string> Strings(const std::string& group, const std::string& name, int count) const {
    std::vector<std::string> values;
    for (int part = 1;; ++part) {
      const std::string key = group + ":" + (part == 1 ? name : name + std::to_string(part));
      const auto it = params_.find(key);
      if (it == params_.end() || it->second.type != -1) break;
      const Parameter& p = it->second;
      const size_t length = p.dims.empty() ? 1 : p.dims[0];
      const size_t n = p.dims.size() < 2 ? 1 : p.count() / std::max<size_t>(length, 1);
      for (size_t i = 0; i < n && length > 0; ++i) {
        std::string text(reinterpret_cast<const char*>(p.data + i * length), length);
        while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
        values.push_back(text);
      }
      if (count < 0 || static_cast<int>(values.size()) >= count) break;
    }
    if (count >= 0) values.resize(count);
    return values;
  }

  const uint8_t* bytes_;
  size_t size_;
  std::string origin_;
  std::map<std::string, Parameter> params_;
};

// Writes one parameter record; returns its bytes.
std::string ParameterRecord(const Encoder& e, int group, const std::string& name, int type,
                            const std::vector<int>& dims, const std::string& data, bool last) {
  std::string record;
  record += static_cast<char>(name.size());
  record += static_cast<char>(group);
  record += name;
  const size_t body = 2 + 1 + 1 + dims.size() + data.size() + 1;  // offset, type, ndims, dims, data, desc length
  e.U16(last ? 0 : static_cast<uint16_t>(body), &record);
  record += static_cast<char>(type);
  record += static_cast<char>(dims.size());
  for (int dim : dims) record += static_cast<char>(dim);
  record += data;
  record += '\0';  // no description
  return record;
}

std::string GroupRecord(const Encoder& e, int id, const std::string& name) {
  std::string record;
  record += static_cast<char>(name.size());
  record += static_cast<char>(-id);
  record += name;
  e.U16(3, &record);  // offset word + description length byte
  record += '\0';
  return record;
}

std::string PaddedStrings(const std::vector<std::string>& values, size_t length) {
  std::string data;
  for (const std::string& value : values) {
    std::string padded = value.substr(0, length);
    padded.resize(length, ' ');
    data += padded;
  }
  return data;
}

}  // namespace

std::string MarkerNameProblem(const std::string& name) {
  for (unsigned char c : name) {
    if (c < 0x20 || c == 0x7f) return "marker name '" + name + "' holds control character " + std::to_string(c);
  }
  return "";
}

std::string FrameRateProblem(double rate_hz) {
  if (rate_hz >= kMinFrameRateHz && rate_hz <= kMaxFrameRateHz) return "";
  return "the frame rate " + FormatNumber(rate_hz) + " Hz is not within " + FormatNumber(kMinFrameRateHz) + " Hz to " +
         FormatNumber(kMaxFrameRateHz) + " Hz";
}

int MocapData::CountGaps(int marker) const {
  int gaps = 0;
  for (int f = 0; f < num_frames(); ++f) gaps += gap(f, marker) ? 1 : 0;
  return gaps;
}

MocapData ParseC3d(const std::string& bytes, const std::string& origin) { return C3dReader(bytes, origin).Read(); }

MocapData ReadC3d(const std::string& path) { return ParseC3d(ReadFileBytes(path), path); }

std::string C3dBytes(const MocapData& data, const C3dWriteOptions& options) {
  const int points = data.num_markers();
  const int frames = data.num_frames();
  if (points > 255) throw InputError("C3D writer: at most 255 markers, not " + std::to_string(points));
  if (frames > 1000000000) throw InputError("C3D writer: at most 1e9 frames, not " + std::to_string(frames));
  if (options.units != "mm" && options.units != "m") throw InputError("C3D writer: units must be mm or m");
  const double per_metre = options.units == "mm" ? 1e3 : 1.0;
  const Encoder e(options.processor);

  // Integer data: the scale that fits the largest coordinate in 16 bits.
  double largest = 0;
  for (const Eigen::Vector3d& p : data.positions) {
    if (std::isfinite(p.x())) largest = std::max(largest, p.cwiseAbs().maxCoeff() * per_metre);
  }
  const float scale = options.floating_point ? -1.0f : static_cast<float>(std::max(largest, 1e-6) / 32000.0);

  // Parameter section: POINT and ANALOG groups.
  size_t label_length = 4;
  for (const std::string& label : data.labels) label_length = std::max(label_length, label.size());
  std::vector<std::string> descriptions = data.descriptions;
  descriptions.resize(points);
  size_t description_length = 1;
  for (const std::string& text : descriptions) description_length = std::max(description_length, text.size());
  auto i16 = [&](int value) {
    std::string s;
    e.I16(static_cast<int16_t>(value), &s);
    return s;
  };
  auto f32 = [&](double value) {
    std::string s;
    e.F32(static_cast<float>(value), &s);
    return s;
  };
  std::vector<std::string> records;
  records.push_back(GroupRecord(e, 1, "POINT"));
  records.push_back(ParameterRecord(e, 1, "USED", 2, {}, i16(points), false));
  records.push_back(ParameterRecord(e, 1, "SCALE", 4, {}, f32(scale), false));
  records.push_back(ParameterRecord(e, 1, "RATE", 4, {}, f32(data.rate_hz), false));
  // A long trial (over 65535 frames) stores its count as a float, in
  // POINT:FRAMES and POINT:LONG_FRAMES, and its frame numbers in TRIAL.
  const bool long_trial = frames > 65535;
  if (long_trial) {
    records.push_back(ParameterRecord(e, 1, "FRAMES", 4, {}, f32(frames), false));
    records.push_back(ParameterRecord(e, 1, "LONG_FRAMES", 4, {}, f32(frames), false));
  } else {
    records.push_back(
        ParameterRecord(e, 1, "FRAMES", 2, {}, i16(static_cast<int16_t>(static_cast<uint16_t>(frames))), false));
  }
  records.push_back(ParameterRecord(e, 1, "UNITS", -1, {static_cast<int>(options.units.size())}, options.units, false));
  records.push_back(ParameterRecord(e, 1, "LABELS", -1, {static_cast<int>(label_length), points},
                                    PaddedStrings(data.labels, label_length), false));
  records.push_back(ParameterRecord(e, 1, "DESCRIPTIONS", -1, {static_cast<int>(description_length), points},
                                    PaddedStrings(descriptions, description_length), false));
  // DATA_START is filled in once the parameter section's size is known.
  const size_t data_start_record = records.size();
  records.push_back("");
  records.push_back(GroupRecord(e, 2, "ANALOG"));
  records.push_back(ParameterRecord(e, 2, "USED", 2, {}, i16(0), false));
  records.push_back(ParameterRecord(e, 2, "RATE", 4, {}, f32(data.rate_hz), !long_trial));
  if (long_trial) {
    auto frame_words = [&](long frame) {
      return i16(static_cast<int>(frame & 0xffff)) + i16(static_cast<int>(frame >> 16));
    };
    records.push_back(GroupRecord(e, 3, "TRIAL"));
    records.push_back(ParameterRecord(e, 3, "ACTUAL_START_FIELD", 2, {2}, frame_words(1), false));
    records.push_back(ParameterRecord(e, 3, "ACTUAL_END_FIELD", 2, {2}, frame_words(frames), true));
  }
  size_t parameter_bytes = 4;
  for (const std::string& r : records) parameter_bytes += r.size();
  parameter_bytes += ParameterRecord(e, 1, "DATA_START", 2, {}, i16(0), false).size();
  const int parameter_blocks = static_cast<int>((parameter_bytes + kBlock - 1) / kBlock);
  const int data_block = 2 + parameter_blocks;
  records[data_start_record] = ParameterRecord(e, 1, "DATA_START", 2, {}, i16(data_block), false);

  // Header block.
  std::string header;
  header += static_cast<char>(2);
  header += static_cast<char>(0x50);
  e.U16(static_cast<uint16_t>(points), &header);
  e.U16(0, &header);                                   // analog samples per frame
  e.U16(1, &header);                                   // first frame
  e.U16(static_cast<uint16_t>(std::min(std::max(frames, 1), 65535)), &header);  // last frame
  e.U16(0, &header);                                   // max interpolation gap
  e.F32(scale, &header);
  e.U16(static_cast<uint16_t>(data_block), &header);
  e.U16(1, &header);                                   // analog samples per channel per frame: ANALOG:RATE's
  e.F32(static_cast<float>(data.rate_hz), &header);
  header.resize(kBlock, '\0');

  std::string parameters;
  parameters += static_cast<char>(1);
  parameters += static_cast<char>(0x50);
  parameters += static_cast<char>(parameter_blocks);
  parameters += static_cast<char>(kProcessorBase + 1 + static_cast<int>(options.processor));
  for (const std::string& r : records) parameters += r;
  parameters.resize(static_cast<size_t>(parameter_blocks) * kBlock, '\0');

  // Frames: X, Y, Z, residual word; a gap is all zero with residual -1.
  std::string frames_bytes;
  for (int f = 0; f < frames; ++f) {
    for (int i = 0; i < points; ++i) {
      const Eigen::Vector3d p = data.at(f, i) * per_metre;
      const bool gap = !std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z());
      const size_t index = static_cast<size_t>(f) * points + i;
      const double residual = data.residuals_m.size() == data.positions.size() ? data.residuals_m[index] : 0.0;
      const double magnitude = std::fabs(scale);
      const int word = gap ? -1 : std::min(255, static_cast<int>(std::lround(std::isfinite(residual) ? residual * per_metre / magnitude : 0.0)));
      if (options.floating_point) {
        for (int k = 0; k < 3; ++k) e.F32(gap ? 0.0f : static_cast<float>(p[k]), &frames_bytes);
        e.F32(static_cast<float>(word), &frames_bytes);
      } else {
        for (int k = 0; k < 3; ++k) e.I16(gap ? 0 : static_cast<int16_t>(std::lround(p[k] / scale)), &frames_bytes);
        e.I16(static_cast<int16_t>(word), &frames_bytes);
      }
    }
  }
  frames_bytes.resize((frames_bytes.size() + kBlock - 1) / kBlock * kBlock, '\0');
  return header + parameters + frames_bytes;
}

void WriteC3d(const MocapData& data, const C3dWriteOptions& options, const std::string& path) {
  WriteFileAtomic(path, C3dBytes(data, options));
}

}  // namespace softlab
