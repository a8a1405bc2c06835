#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "cairn/cloud_io/cloud_io.hpp"
#include "bytes_left.hpp"

namespace cairn::cloud_io {
namespace {

struct Field {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  std::size_t offset = 0;  ///< bytes into a point (binary) / value index (ascii)
};

double Value(const Field& f, const unsigned char* p) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (f.type == 'F') return f.size == 8 ? get(double{}) : get(float{});
  if (f.type == 'U') {
    if (f.size == 1) return p[0];
    if (f.size == 2) return get(std::uint16_t{});
    if (f.size == 4) return get(std::uint32_t{});
    return get(std::uint64_t{});
  }
  if (f.size == 1) return static_cast<std::int8_t>(p[0]);
  if (f.size == 2) return get(std::int16_t{});
  if (f.size == 4) return get(std::int32_t{});
  return get(std::int64_t{});
}

// LZF (Marc Lehmann's format, as PCL writes binary_compressed): literal runs "000LLLLL" + L+1
// bytes, back references "LLLooooo oooooooo" (+ a length byte when LLL = 7).
bool LzfDecompress(const unsigned char* in, std::size_t in_len, unsigned char* out, std::size_t out_len) {
  std::size_t ip = 0, op = 0;
  while (ip < in_len) {
    unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (op + len > out_len || ip + len > in_len) return false;
      std::memcpy(out + op, in + ip, len);
      op += len;
      ip += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_len) return false;
        len += in[ip++];
      }
      len += 2;
      if (ip >= in_len) return false;
      const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
      if (back > op || op + len > out_len) return false;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
  }
  return op == out_len;
}

// The most values a field may repeat (PCL's largest histogram fields hold a few hundred).
constexpr std::size_t kMaxCount = 4096;

struct Bad {
  std::string message;
};

}  // namespace

Result<CloudFile> ReadPcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the PCD file"};
  try {
    auto fail = [&](const std::string& why) { throw Bad{path + ": " + why}; };
    std::vector<Field> fields;
    std::size_t width = 0, height = 1, points = 0;
    bool have_points = false;
    std::string data, line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      std::string key;
      ss >> key;
      std::vector<std::string> vals;
      for (std::string v; ss >> v;) vals.push_back(v);
      auto per_field = [&](auto apply) {
        if (vals.size() != fields.size()) fail(key + " lists " + std::to_string(vals.size()) + " values for " + std::to_string(fields.size()) + " fields");
        for (std::size_t i = 0; i < vals.size(); ++i) apply(fields[i], vals[i]);
      };
      auto number = [&](const std::string& v) -> std::size_t {
        char* end = nullptr;
        const unsigned long long x = std::strtoull(v.c_str(), &end, 10);
        if (*end != '\0' || v.empty()) fail(key + " '" + v + "' is not a count");
        return static_cast<std::size_t>(x);
      };
      if (key == "VERSION" || key == "VIEWPOINT") {
      } else if (key == "FIELDS") {
        for (const auto& v : vals) fields.push_back({v});
      } else if (key == "SIZE") {
        per_field([&](Field& f, const std::string& v) {
          f.size = number(v);
          if (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8) fail("SIZE " + v + " not supported");
        });
      } else if (key == "TYPE") {
        per_field([&](Field& f, const std::string& v) {
          if (v != "F" && v != "U" && v != "I") fail("TYPE '" + v + "' (expected F, U or I)");
          f.type = v[0];
        });
      } else if (key == "COUNT") {
        per_field([&](Field& f, const std::string& v) {
          f.count = number(v);
          if (f.count == 0 || f.count > kMaxCount) fail("COUNT " + v + " (expected 1 to " + std::to_string(kMaxCount) + ")");
        });
      } else if (key == "WIDTH" && vals.size() == 1) {
        width = number(vals[0]);
      } else if (key == "HEIGHT" && vals.size() == 1) {
        height = number(vals[0]);
      } else if (key == "POINTS" && vals.size() == 1) {
        points = number(vals[0]);
        have_points = true;
      } else if (key == "DATA" && vals.size() == 1) {
        data = vals[0];
        break;
      } else {
        fail("bad header line '" + line + "'");
      }
    }
    if (data.empty()) fail("no DATA line");
    if (width > kMaxPoints || height > kMaxPoints || (width > 0 && height > kMaxPoints / width)) fail("too many points");
    if (!have_points) points = width * height;
    if (points != width * height) fail("POINTS " + std::to_string(points) + " != WIDTH x HEIGHT");
    if (points > kMaxPoints) fail("too many points");
    // What follows the header bounds every allocation below: a header cannot promise more than
    // the file holds (a corrupt or hostile one would otherwise allocate gigabytes).
    const std::size_t body = BytesLeft(in);
    int ix = -1, iy = -1, iz = -1, ii = -1, ir = -1;
    std::size_t stride = 0, values = 0;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      Field& f = fields[i];
      if (f.name == "x") ix = static_cast<int>(i);
      if (f.name == "y") iy = static_cast<int>(i);
      if (f.name == "z") iz = static_cast<int>(i);
      if (f.name == "intensity") ii = static_cast<int>(i);
      if (f.name == "ring") ir = static_cast<int>(i);
      f.offset = data == "ascii" ? values : stride;
      stride += f.size * f.count;
      values += f.count;
    }
    if (ix < 0 || iy < 0 || iz < 0) fail("FIELDS need x, y and z");

    CloudFile c;
    c.width = static_cast<int>(width);
    c.height = static_cast<int>(height);
    // An ascii point takes at least two bytes a value; a binary one its stride.
    const std::size_t room = data == "ascii" ? std::min(points, body / (2 * values)) : std::min(points, body / stride);
    c.points.reserve(room);
    if (ii >= 0) c.intensity.reserve(room);
    if (ir >= 0) c.ring.reserve(room);
    // A ring is a laser's number: whole and at least 0.
    const auto add_ring = [&](double v, std::size_t p) {
      if (!(v >= 0 && v <= 65535 && v == std::floor(v))) fail("point " + std::to_string(p) + ": ring " + std::to_string(v) + " is not a laser number");
      c.ring.push_back(static_cast<int>(v));
    };
    if (data == "ascii") {
      std::vector<double> v(values);
      for (std::size_t p = 0; p < points; ++p) {
        if (!std::getline(in, line)) fail("truncated: " + std::to_string(p) + " of " + std::to_string(points) + " points");
        std::istringstream ss(line);
        std::string tok;
        for (double& x : v) {
          char* end = nullptr;
          if (!(ss >> tok) || (x = std::strtod(tok.c_str(), &end), *end != '\0')) fail("bad point line " + std::to_string(p));
        }
        c.points.emplace_back(static_cast<float>(v[fields[ix].offset]), static_cast<float>(v[fields[iy].offset]),
                              static_cast<float>(v[fields[iz].offset]));
        if (ii >= 0) c.intensity.push_back(static_cast<float>(v[fields[ii].offset]));
        if (ir >= 0) add_ring(v[fields[ir].offset], p);
      }
      return c;
    }
    if (data == "binary" && body < points * stride) {
      fail("truncated: the header promises " + std::to_string(points) + " points of " + std::to_string(stride) + " bytes");
    }
    // LZF turns 3 bytes into at most 264: a larger promise than that cannot be in the file.
    if (data == "binary_compressed" && (body < 8 || points * stride > 88 * (body - 8) + 8)) {
      fail("compressed data of " + std::to_string(body) + " bytes cannot hold " + std::to_string(points) + " points of " + std::to_string(stride) + " bytes");
    }
    std::vector<unsigned char> buf(points * stride);
    if (data == "binary") {
      if (!in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size()))) {
        fail("truncated: the header promises " + std::to_string(points) + " points of " + std::to_string(stride) + " bytes");
      }
      for (std::size_t p = 0; p < points; ++p) {
        const unsigned char* row = &buf[p * stride];
        c.points.emplace_back(static_cast<float>(Value(fields[ix], row + fields[ix].offset)),
                              static_cast<float>(Value(fields[iy], row + fields[iy].offset)),
                              static_cast<float>(Value(fields[iz], row + fields[iz].offset)));
        if (ii >= 0) c.intensity.push_back(static_cast<float>(Value(fields[ii], row + fields[ii].offset)));
        if (ir >= 0) add_ring(Value(fields[ir], row + fields[ir].offset), p);
      }
    } else if (data == "binary_compressed") {
      std::uint32_t sizes[2];
      if (!in.read(reinterpret_cast<char*>(sizes), 8)) fail("truncated compressed header");
      if (sizes[1] != buf.size()) fail("compressed block holds " + std::to_string(sizes[1]) + " bytes, the header promises " + std::to_string(buf.size()));
      if (sizes[0] > body - 8) fail("truncated compressed data: " + std::to_string(sizes[0]) + " bytes promised, " + std::to_string(body - 8) + " in the file");
      std::vector<unsigned char> packed(sizes[0]);
      if (!in.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(packed.size()))) fail("truncated compressed data");
      if (!LzfDecompress(packed.data(), packed.size(), buf.data(), buf.size())) fail("corrupt compressed data");
      // Decompressed data is field-major: all x, then all y, ...
      std::vector<std::size_t> base(fields.size());
      std::size_t acc = 0;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        base[i] = acc;
        acc += fields[i].size * fields[i].count * points;
      }
      auto at = [&](int f, std::size_t p) { return Value(fields[f], &buf[base[f] + p * fields[f].size * fields[f].count]); };
      for (std::size_t p = 0; p < points; ++p) {
        c.points.emplace_back(static_cast<float>(at(ix, p)), static_cast<float>(at(iy, p)), static_cast<float>(at(iz, p)));
        if (ii >= 0) c.intensity.push_back(static_cast<float>(at(ii, p)));
        if (ir >= 0) add_ring(at(ir, p), p);
      }
    } else {
      fail("DATA '" + data + "' (expected ascii, binary or binary_compressed)");
    }
    return c;
  } catch (const Bad& e) {
    return Error{e.message};
  }
}

}  // namespace cairn::cloud_io
