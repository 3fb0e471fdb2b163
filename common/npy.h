// NumPy .npy files: the exchange format of i2a's command-line tools and tests.
//
// read_npy_bytes() parses versions 1.0, 2.0 and 3.0 of the format, C order
// only, little-endian or byte-order-free dtypes: float32 (<f4), float64 (<f8),
// int64 (<i8), int32 (<i4), uint8 (|u1), bool (|b1). Anything else is an error
// that names the file and the problem. These functions allocate: they belong
// to set-up and I/O, never to an inference or a control loop.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace i2a {

enum class NpyDtype : uint8_t { kF32, kF64, kI64, kI32, kU8, kBool };

const char* npy_dtype_descr(NpyDtype dtype);  // "<f4", ...
size_t npy_dtype_size(NpyDtype dtype);

struct NpyArray {
  NpyDtype dtype = NpyDtype::kF32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  // element bytes, C order, little-endian

  int64_t num_elements() const;
  std::string shape_string() const;  // "(1, 2, 9)"
  const float* f32() const { return reinterpret_cast<const float*>(data.data()); }
  const double* f64() const { return reinterpret_cast<const double*>(data.data()); }
  const int64_t* i64() const { return reinterpret_cast<const int64_t*>(data.data()); }
};

// Parses a whole .npy image held in memory; `name` only labels errors.
Result<NpyArray> parse_npy(std::string_view bytes, const std::string& name);
Result<NpyArray> read_npy(const std::string& path);

// Converts any numeric array to float32 (float64 is rounded to nearest).
Result<std::vector<float>> npy_as_f32(const NpyArray& array, const std::string& name);

Status write_npy(const std::string& path, NpyDtype dtype, const std::vector<int64_t>& shape,
                 const void* data);

}  // namespace i2a
