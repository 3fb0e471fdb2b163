#include "goal/ply_io.h"

#include "goal/file_io.h"

#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

namespace i2a::goal {
namespace {

enum class Format { kAscii, kBinaryLe, kBinaryBe };
enum class Type : uint8_t { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

struct Property {
  std::string name;
  bool is_list = false;
  Type type = Type::kF32;        // value type
  Type count_type = Type::kU8;   // list count type
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

constexpr uint64_t kMaxVertices = 200'000'000;
constexpr size_t kMaxHeader = 1 << 16;

Status fail(const std::string& name, const std::string& what) {
  return Status::error("ply '" + name + "': " + what);
}

bool parse_type(std::string_view s, Type* t) {
  struct Entry { const char* a; const char* b; Type t; };
  static const Entry kTypes[] = {
      {"char", "int8", Type::kI8},     {"uchar", "uint8", Type::kU8},   {"short", "int16", Type::kI16},
      {"ushort", "uint16", Type::kU16}, {"int", "int32", Type::kI32},    {"uint", "uint32", Type::kU32},
      {"float", "float32", Type::kF32}, {"double", "float64", Type::kF64},
  };
  for (const Entry& e : kTypes) {
    if (s == e.a || s == e.b) {
      *t = e.t;
      return true;
    }
  }
  return false;
}

size_t type_size(Type t) {
  switch (t) {
    case Type::kI8: case Type::kU8: return 1;
    case Type::kI16: case Type::kU16: return 2;
    case Type::kI32: case Type::kU32: case Type::kF32: return 4;
    case Type::kF64: return 8;
  }
  return 0;
}

bool is_float(Type t) { return t == Type::kF32 || t == Type::kF64; }

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

bool parse_u64(std::string_view s, uint64_t* v) {
  if (s.empty() || s.size() > 19) return false;
  uint64_t r = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    r = r * 10 + static_cast<uint64_t>(c - '0');
  }
  *v = r;
  return true;
}

// Reads one binary scalar at `p` as double, honouring the file's byte order.
double read_binary(const char* p, Type t, bool big_endian) {
  unsigned char b[8];
  const size_t n = type_size(t);
  std::memcpy(b, p, n);
  if (big_endian != (std::endian::native == std::endian::big)) {
    for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  }
  switch (t) {
    case Type::kI8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case Type::kU8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
    case Type::kI16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::kU16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::kI32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::kU32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::kF32: { float v; std::memcpy(&v, b, 4); return static_cast<double>(v); }
    case Type::kF64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0.0;
}

// Token reader over the ASCII body.
class Tokens {
 public:
  explicit Tokens(std::string_view body) : body_(body) {}
  bool next(std::string_view* tok) {
    while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
    if (pos_ >= body_.size()) return false;
    size_t end = pos_;
    while (end < body_.size() && !std::isspace(static_cast<unsigned char>(body_[end]))) ++end;
    *tok = body_.substr(pos_, end - pos_);
    pos_ = end;
    return true;
  }

 private:
  std::string_view body_;
  size_t pos_ = 0;
};

bool parse_number(std::string_view tok, double* v) {
  if (tok.empty() || tok.size() > 64) return false;
  char buf[65];
  std::memcpy(buf, tok.data(), tok.size());
  buf[tok.size()] = '\0';
  char* end = nullptr;
  *v = std::strtod(buf, &end);
  return end == buf + tok.size();
}

uint8_t color_from(double v, Type t) {
  if (is_float(t)) v = v * 255.0;
  if (!(v >= 0.0)) return 0;  // also NaN
  if (v >= 255.0) return 255;
  return static_cast<uint8_t>(std::nearbyint(v));
}

struct VertexLayout {
  int x = -1, y = -1, z = -1, r = -1, g = -1, b = -1;
};

}  // namespace

Result<PointCloud> parse_ply(std::string_view bytes, const std::string& name) {
  if (bytes.size() < 4 || bytes.substr(0, 3) != "ply" || (bytes[3] != '\n' && bytes[3] != '\r')) {
    return fail(name, "missing 'ply' magic line");
  }
  const size_t header_end_tag = bytes.find("end_header");
  if (header_end_tag == std::string_view::npos || header_end_tag > kMaxHeader) {
    return fail(name, "no 'end_header' line in the first 64 KiB");
  }
  size_t body_begin = bytes.find('\n', header_end_tag);
  if (body_begin == std::string_view::npos) return fail(name, "header is not terminated by a newline");
  ++body_begin;
  const std::string_view header = bytes.substr(0, header_end_tag);

  Format format = Format::kAscii;
  bool have_format = false;
  std::vector<Element> elements;
  size_t line_begin = 0;
  int line_no = 0;
  while (line_begin < header.size()) {
    size_t line_end = header.find('\n', line_begin);
    if (line_end == std::string_view::npos) line_end = header.size();
    const std::string_view line = header.substr(line_begin, line_end - line_begin);
    line_begin = line_end + 1;
    ++line_no;
    if (line_no == 1) continue;  // "ply"
    const std::vector<std::string_view> w = split_words(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    const std::string where = "header line " + std::to_string(line_no) + " '" + std::string(line) + "': ";
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0") return fail(name, where + "expected 'format <type> 1.0'");
      if (w[1] == "ascii") format = Format::kAscii;
      else if (w[1] == "binary_little_endian") format = Format::kBinaryLe;
      else if (w[1] == "binary_big_endian") format = Format::kBinaryBe;
      else return fail(name, where + "unknown format '" + std::string(w[1]) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      uint64_t count = 0;
      if (w.size() != 3 || !parse_u64(w[2], &count)) return fail(name, where + "expected 'element <name> <count>'");
      elements.push_back(Element{std::string(w[1]), count, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) return fail(name, where + "property before any element");
      Property prop;
      if (w.size() == 5 && w[1] == "list") {
        prop.is_list = true;
        if (!parse_type(w[2], &prop.count_type) || is_float(prop.count_type) || !parse_type(w[3], &prop.type)) {
          return fail(name, where + "bad list property types");
        }
        prop.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!parse_type(w[1], &prop.type)) return fail(name, where + "unknown property type '" + std::string(w[1]) + "'");
        prop.name = std::string(w[2]);
      } else {
        return fail(name, where + "expected 'property <type> <name>'");
      }
      elements.back().properties.push_back(prop);
    } else {
      return fail(name, where + "unknown keyword");
    }
  }
  if (!have_format) return fail(name, "no 'format' line");
  for (const Element& el : elements) {
    // An element without properties occupies no bytes, so a huge count would
    // only spin; no writer produces one.
    if (el.properties.empty() && el.count > 0) return fail(name, "element '" + el.name + "' has no properties");
  }

  size_t vertex_element = elements.size();
  for (size_t e = 0; e < elements.size(); ++e) {
    if (elements[e].name == "vertex") {
      vertex_element = e;
      break;
    }
  }
  if (vertex_element == elements.size()) return fail(name, "no 'vertex' element");
  const Element& ve = elements[vertex_element];
  if (ve.count == 0) return fail(name, "vertex count is 0 (empty cloud)");
  if (ve.count > kMaxVertices) return fail(name, "vertex count " + std::to_string(ve.count) + " exceeds the limit of 200000000");

  VertexLayout lay;
  for (size_t i = 0; i < ve.properties.size(); ++i) {
    const Property& p = ve.properties[i];
    int* slot = nullptr;
    if (p.name == "x") slot = &lay.x;
    else if (p.name == "y") slot = &lay.y;
    else if (p.name == "z") slot = &lay.z;
    else if (p.name == "red") slot = &lay.r;
    else if (p.name == "green") slot = &lay.g;
    else if (p.name == "blue") slot = &lay.b;
    if (slot == nullptr) continue;
    if (p.is_list) return fail(name, "vertex property '" + p.name + "' is a list, expected a scalar");
    if (*slot >= 0) return fail(name, "vertex property '" + p.name + "' appears twice");
    *slot = static_cast<int>(i);
  }
  if (lay.x < 0 || lay.y < 0 || lay.z < 0) return fail(name, "vertex element lacks one of the properties x, y, z");
  const bool has_color = lay.r >= 0 && lay.g >= 0 && lay.b >= 0;

  const std::string_view body = bytes.substr(body_begin);
  PointCloud cloud;
  std::vector<double> values;

  if (format == Format::kAscii) {
    Tokens tokens(body);
    std::string_view tok;
    for (size_t e = 0; e <= vertex_element; ++e) {
      const Element& el = elements[e];
      const bool is_vertex = e == vertex_element;
      if (is_vertex) {
        // Each vertex needs at least one character per property plus a
        // separator, so a count the body cannot hold is rejected up front.
        if (ve.count > body.size() / (2 * ve.properties.size())) {
          return fail(name, "vertex count " + std::to_string(ve.count) + " does not fit in " +
                                std::to_string(body.size()) + " bytes of ASCII data");
        }
        cloud.points.reserve(static_cast<size_t>(ve.count));
        if (has_color) cloud.colors.reserve(static_cast<size_t>(ve.count));
      }
      values.assign(el.properties.size(), 0.0);
      for (uint64_t i = 0; i < el.count; ++i) {
        for (size_t k = 0; k < el.properties.size(); ++k) {
          const Property& p = el.properties[k];
          if (!tokens.next(&tok)) return fail(name, "truncated ASCII data in element '" + el.name + "' at item " + std::to_string(i));
          double v = 0.0;
          if (!parse_number(tok, &v)) return fail(name, "bad number '" + std::string(tok.substr(0, 32)) + "' in element '" + el.name + "' at item " + std::to_string(i));
          if (p.is_list) {
            if (!(v >= 0.0) || v > 1e6 || v != std::floor(v)) return fail(name, "bad list count in element '" + el.name + "'");
            for (uint64_t j = 0; j < static_cast<uint64_t>(v); ++j) {
              if (!tokens.next(&tok)) return fail(name, "truncated ASCII list in element '" + el.name + "'");
            }
          }
          values[k] = v;
        }
        if (is_vertex) {
          const Eigen::Vector3d q(values[static_cast<size_t>(lay.x)], values[static_cast<size_t>(lay.y)], values[static_cast<size_t>(lay.z)]);
          if (!q.allFinite()) return fail(name, "vertex " + std::to_string(i) + " has a non-finite coordinate");
          cloud.points.push_back(q);
          if (has_color) {
            const Property& pr = ve.properties[static_cast<size_t>(lay.r)];
            cloud.colors.push_back({color_from(values[static_cast<size_t>(lay.r)], pr.type),
                                    color_from(values[static_cast<size_t>(lay.g)], ve.properties[static_cast<size_t>(lay.g)].type),
                                    color_from(values[static_cast<size_t>(lay.b)], ve.properties[static_cast<size_t>(lay.b)].type)});
          }
        }
      }
    }
    return cloud;
  }

  const bool big = format == Format::kBinaryBe;
  size_t pos = 0;
  for (size_t e = 0; e <= vertex_element; ++e) {
    const Element& el = elements[e];
    const bool is_vertex = e == vertex_element;
    bool fixed = true;
    size_t stride = 0;
    for (const Property& p : el.properties) {
      if (p.is_list) fixed = false;
      else stride += type_size(p.type);
    }
    if (fixed) {
      const size_t avail = body.size() - pos;
      if (stride == 0 && el.count > 0 && is_vertex) return fail(name, "vertex element has no properties");
      if (stride > 0 && el.count > avail / stride) {
        return fail(name, "truncated binary data: element '" + el.name + "' needs " + std::to_string(el.count) + " x " +
                              std::to_string(stride) + " bytes, " + std::to_string(avail) + " remain");
      }
    }
    if (is_vertex) {
      cloud.points.reserve(static_cast<size_t>(el.count));
      if (has_color) cloud.colors.reserve(static_cast<size_t>(el.count));
    }
    values.assign(el.properties.size(), 0.0);
    for (uint64_t i = 0; i < el.count; ++i) {
      for (size_t k = 0; k < el.properties.size(); ++k) {
        const Property& p = el.properties[k];
        if (p.is_list) {
          const size_t cs = type_size(p.count_type);
          if (body.size() - pos < cs) return fail(name, "truncated binary list in element '" + el.name + "'");
          const double c = read_binary(body.data() + pos, p.count_type, big);
          pos += cs;
          if (!(c >= 0.0)) return fail(name, "negative list count in element '" + el.name + "'");
          const size_t bytes_needed = static_cast<size_t>(c) * type_size(p.type);
          if (body.size() - pos < bytes_needed) return fail(name, "truncated binary list in element '" + el.name + "'");
          pos += bytes_needed;
          values[k] = c;
        } else {
          const size_t ts = type_size(p.type);
          if (body.size() - pos < ts) return fail(name, "truncated binary data in element '" + el.name + "' at item " + std::to_string(i));
          values[k] = read_binary(body.data() + pos, p.type, big);
          pos += ts;
        }
      }
      if (is_vertex) {
        const Eigen::Vector3d q(values[static_cast<size_t>(lay.x)], values[static_cast<size_t>(lay.y)], values[static_cast<size_t>(lay.z)]);
        if (!q.allFinite()) return fail(name, "vertex " + std::to_string(i) + " has a non-finite coordinate");
        cloud.points.push_back(q);
        if (has_color) {
          cloud.colors.push_back({color_from(values[static_cast<size_t>(lay.r)], ve.properties[static_cast<size_t>(lay.r)].type),
                                  color_from(values[static_cast<size_t>(lay.g)], ve.properties[static_cast<size_t>(lay.g)].type),
                                  color_from(values[static_cast<size_t>(lay.b)], ve.properties[static_cast<size_t>(lay.b)].type)});
        }
      }
    }
  }
  return cloud;
}

Result<PointCloud> read_ply(const std::string& path) {
  std::string bytes;
  const Status st = read_file_bytes(path, size_t{1} << 34, &bytes);
  if (!st.is_ok()) return Status::error("ply " + st.message());
  return parse_ply(bytes, path);
}

std::string serialize_ply(const PointCloud& cloud) {
  const bool colors = cloud.has_colors();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by i2a-rt\nelement vertex " << cloud.size()
         << "\nproperty double x\nproperty double y\nproperty double z\n";
  if (colors) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header << "end_header\n";
  std::string out = header.str();
  const size_t stride = 24 + (colors ? 3 : 0);
  const size_t base = out.size();
  out.resize(base + stride * cloud.size());
  char* p = out.data() + base;
  for (size_t i = 0; i < cloud.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      double v = cloud.points[i][k];
      uint64_t bits;
      std::memcpy(&bits, &v, 8);
      if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap64(bits);
      std::memcpy(p, &bits, 8);
      p += 8;
    }
    if (colors) {
      std::memcpy(p, cloud.colors[i].data(), 3);
      p += 3;
    }
  }
  return out;
}

}  // namespace i2a::goal
