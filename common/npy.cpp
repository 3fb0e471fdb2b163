#include "common/npy.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace i2a {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;

Status fail(const std::string& name, const std::string& what) {
  return Status::error("npy '" + name + "': " + what);
}

// Finds the value text of 'key' in the header dict, e.g. for "'descr': '<f4'"
// returns "'<f4'". The header is a Python dict literal written by numpy; we
// accept exactly the three keys numpy writes, in any order.
bool find_value(std::string_view header, std::string_view key, std::string_view* value) {
  std::string quoted = "'" + std::string(key) + "'";
  size_t pos = header.find(quoted);
  if (pos == std::string_view::npos) return false;
  pos = header.find(':', pos + quoted.size());
  if (pos == std::string_view::npos) return false;
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  if (pos >= header.size()) return false;
  size_t end = pos;
  if (header[pos] == '(') {
    end = header.find(')', pos);
    if (end == std::string_view::npos) return false;
    ++end;
  } else if (header[pos] == '\'') {
    end = header.find('\'', pos + 1);
    if (end == std::string_view::npos) return false;
    ++end;
  } else {
    while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  }
  *value = header.substr(pos, end - pos);
  return true;
}

bool parse_dtype(std::string_view descr, NpyDtype* dtype) {
  struct Entry { const char* text; NpyDtype dtype; };
  static const Entry kEntries[] = {
      {"'<f4'", NpyDtype::kF32}, {"'<f8'", NpyDtype::kF64}, {"'<i8'", NpyDtype::kI64},
      {"'<i4'", NpyDtype::kI32}, {"'|u1'", NpyDtype::kU8},  {"'|b1'", NpyDtype::kBool},
  };
  for (const Entry& e : kEntries) {
    if (descr == e.text) {
      *dtype = e.dtype;
      return true;
    }
  }
  return false;
}

bool parse_shape(std::string_view text, std::vector<int64_t>* shape) {
  // "(1, 2, 9)", "(5,)", "()"
  if (text.size() < 2 || text.front() != '(' || text.back() != ')') return false;
  text = text.substr(1, text.size() - 2);
  shape->clear();
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == ',')) ++i;
    if (i >= text.size()) break;
    if (text[i] < '0' || text[i] > '9') return false;
    int64_t v = 0;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') {
      if (v > (std::numeric_limits<int64_t>::max() - 9) / 10) return false;
      v = v * 10 + (text[i] - '0');
      ++i;
    }
    shape->push_back(v);
    if (shape->size() > 16) return false;
  }
  return true;
}

}  // namespace

const char* npy_dtype_descr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kF32: return "<f4";
    case NpyDtype::kF64: return "<f8";
    case NpyDtype::kI64: return "<i8";
    case NpyDtype::kI32: return "<i4";
    case NpyDtype::kU8: return "|u1";
    case NpyDtype::kBool: return "|b1";
  }
  return "?";
}

size_t npy_dtype_size(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kF32: return 4;
    case NpyDtype::kF64: return 8;
    case NpyDtype::kI64: return 8;
    case NpyDtype::kI32: return 4;
    case NpyDtype::kU8: return 1;
    case NpyDtype::kBool: return 1;
  }
  return 0;
}

int64_t NpyArray::num_elements() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string NpyArray::shape_string() const {
  std::ostringstream s;
  s << '(';
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) s << ',';
  s << ')';
  return s.str();
}

Result<NpyArray> parse_npy(std::string_view bytes, const std::string& name) {
  if (bytes.size() < kMagicSize + 4 || std::memcmp(bytes.data(), kMagic, kMagicSize) != 0)
    return fail(name, "not a NumPy .npy file (bad magic)");
  const auto major = static_cast<uint8_t>(bytes[6]);
  size_t header_len = 0;
  size_t prefix = 0;
  if (major == 1) {
    header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<size_t>(static_cast<uint8_t>(bytes[9])) << 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return fail(name, "truncated header");
    header_len = 0;
    for (int i = 0; i < 4; ++i) header_len |= static_cast<size_t>(static_cast<uint8_t>(bytes[8 + i])) << (8 * i);
    prefix = 12;
  } else {
    return fail(name, "unsupported format version " + std::to_string(major));
  }
  if (header_len > bytes.size() - prefix) return fail(name, "truncated header");
  std::string_view header = bytes.substr(prefix, header_len);

  NpyArray array;
  std::string_view value;
  if (!find_value(header, "descr", &value)) return fail(name, "header has no 'descr'");
  if (!parse_dtype(value, &array.dtype))
    return fail(name, "unsupported dtype " + std::string(value) +
                          " (supported: <f4 <f8 <i8 <i4 |u1 |b1, little-endian)");
  if (!find_value(header, "fortran_order", &value)) return fail(name, "header has no 'fortran_order'");
  if (value != "False") return fail(name, "Fortran-order arrays are not supported; save with C order");
  if (!find_value(header, "shape", &value) || !parse_shape(value, &array.shape))
    return fail(name, "header has no valid 'shape'");

  const size_t elem = npy_dtype_size(array.dtype);
  uint64_t count = 1;
  for (int64_t d : array.shape) {
    if (d != 0 && count > std::numeric_limits<uint64_t>::max() / static_cast<uint64_t>(d) / elem)
      return fail(name, "shape " + array.shape_string() + " overflows");
    count *= static_cast<uint64_t>(d);
  }
  const uint64_t nbytes = count * elem;
  const size_t data_start = prefix + header_len;
  const uint64_t available = bytes.size() - data_start;
  if (nbytes != available)
    return fail(name, "shape " + array.shape_string() + " needs " + std::to_string(nbytes) +
                          " data bytes, file has " + std::to_string(available));
  array.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(data_start), bytes.end());
  return array;
}

Result<NpyArray> read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return fail(path, "read error");
  const std::string bytes = buffer.str();
  return parse_npy(bytes, path);
}

Result<std::vector<float>> npy_as_f32(const NpyArray& array, const std::string& name) {
  const auto n = static_cast<size_t>(array.num_elements());
  std::vector<float> out(n);
  switch (array.dtype) {
    case NpyDtype::kF32:
      std::memcpy(out.data(), array.data.data(), n * 4);
      break;
    case NpyDtype::kF64:
      for (size_t i = 0; i < n; ++i) out[i] = static_cast<float>(array.f64()[i]);
      break;
    default:
      return fail(name, std::string("expected a float32 or float64 array, got ") +
                            npy_dtype_descr(array.dtype));
  }
  return out;
}

Status write_npy(const std::string& path, NpyDtype dtype, const std::vector<int64_t>& shape,
                 const void* data) {
  std::ostringstream dict;
  dict << "{'descr': '" << npy_dtype_descr(dtype) << "', 'fortran_order': False, 'shape': (";
  int64_t count = 1;
  for (size_t i = 0; i < shape.size(); ++i) {
    dict << (i ? ", " : "") << shape[i];
    count *= shape[i];
  }
  if (shape.size() == 1) dict << ',';
  dict << "), }";
  std::string header = dict.str();
  // Pad with spaces so that magic + length + header + '\n' is a multiple of 64.
  const size_t unpadded = kMagicSize + 4 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');

  // Written under a temporary name and renamed, so a reader never sees a
  // half-written array and a failed write leaves any old file in place.
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) return fail(path, "cannot create file");
  out.write(kMagic, kMagicSize);
  const char version[2] = {1, 0};
  out.write(version, 2);
  const auto len = static_cast<uint16_t>(header.size());
  const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_bytes, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(static_cast<const char*>(data),
            static_cast<std::streamsize>(static_cast<size_t>(count) * npy_dtype_size(dtype)));
  out.close();
  if (!out) {
    std::remove(tmp.c_str());
    return fail(path, "write error");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return fail(path, "cannot rename the temporary file into place");
  }
  return Status::ok();
}

}  // namespace i2a
