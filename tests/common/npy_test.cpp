// .npy reading and writing: round trips, the formats numpy writes, and a
// named error for each way a file can be unreadable.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/npy.h"

namespace i2a {
namespace {

std::string header_v1(const std::string& dict) {
  std::string h = dict;
  const size_t unpadded = 10 + h.size() + 1;
  h.append((64 - unpadded % 64) % 64, ' ');
  h.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back(1);
  out.push_back(0);
  out.push_back(static_cast<char>(h.size() & 0xff));
  out.push_back(static_cast<char>(h.size() >> 8));
  return out + h;
}

TEST(Npy, WriteThenReadRoundTrips) {
  const auto path = std::filesystem::temp_directory_path() / "i2a_npy_roundtrip.npy";
  const float values[6] = {1.5f, -2.0f, 3.25f, 0.0f, 1e-30f, 7.0f};
  ASSERT_TRUE(write_npy(path.string(), NpyDtype::kF32, {2, 3}, values).is_ok());
  auto a = read_npy(path.string());
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  EXPECT_EQ(a.value().shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.value().shape_string(), "(2, 3)");
  for (int i = 0; i < 6; ++i) EXPECT_EQ(a.value().f32()[i], values[i]);
  std::filesystem::remove(path);
}

TEST(Npy, ParsesScalarsOneDimAndVersion2) {
  std::string one = header_v1("{'descr': '<i8', 'fortran_order': False, 'shape': (3,), }") + std::string(24, '\0');
  auto a = parse_npy(one, "one");
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  EXPECT_EQ(a.value().shape_string(), "(3,)");
  std::string scalar = header_v1("{'descr': '<f8', 'fortran_order': False, 'shape': (), }") + std::string(8, '\0');
  ASSERT_TRUE(parse_npy(scalar, "scalar").is_ok());
  EXPECT_EQ(parse_npy(scalar, "scalar").value().num_elements(), 1);
  std::string v2 = one;
  v2[6] = 2;  // version 2.0 has a 4-byte header length
  std::string body = one.substr(10);
  const auto len = static_cast<uint32_t>(body.size() - 24);
  v2 = std::string("\x93NUMPY\x02\x00", 8) + std::string(reinterpret_cast<const char*>(&len), 4) + body;
  auto b = parse_npy(v2, "v2");
  ASSERT_TRUE(b.is_ok()) << b.status().message();
}

struct BadCase { const char* name; std::string bytes; const char* expected; };

TEST(Npy, NamesEveryProblem) {
  const std::string ok_header = header_v1("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }");
  const BadCase cases[] = {
      {"empty", "", "bad magic"},
      {"not_npy", "PNG....", "bad magic"},
      {"version", std::string("\x93NUMPY\x07\x00\x00\x00", 10), "unsupported format version 7"},
      {"header_truncated", ok_header.substr(0, 30), "truncated header"},
      {"big_endian", header_v1("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }") + std::string(8, '\0'), "unsupported dtype '>f4'"},
      {"complex", header_v1("{'descr': '<c8', 'fortran_order': False, 'shape': (2,), }") + std::string(16, '\0'), "unsupported dtype"},
      {"fortran", header_v1("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }") + std::string(8, '\0'), "Fortran-order"},
      {"no_shape", header_v1("{'descr': '<f4', 'fortran_order': False, }") + std::string(8, '\0'), "no valid 'shape'"},
      {"short_data", ok_header + std::string(4, '\0'), "needs 8 data bytes, file has 4"},
      {"long_data", ok_header + std::string(12, '\0'), "needs 8 data bytes, file has 12"},
      {"overflow", header_v1("{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904, 8), }"), "overflows"},
  };
  for (const BadCase& c : cases) {
    auto r = parse_npy(c.bytes, c.name);
    ASSERT_FALSE(r.is_ok()) << c.name;
    EXPECT_NE(r.status().message().find(c.expected), std::string::npos) << c.name << ": " << r.status().message();
    EXPECT_NE(r.status().message().find(std::string("npy '") + c.name + "'"), std::string::npos) << c.name;
  }
  auto missing = read_npy("/nonexistent/x.npy");
  ASSERT_FALSE(missing.is_ok());
  EXPECT_NE(missing.status().message().find("npy '/nonexistent/x.npy': cannot open file"), std::string::npos);
}

TEST(Npy, ConvertsFloat64ToFloat32AndRejectsIntegers) {
  std::string f64 = header_v1("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }");
  const double v = 0.1;
  f64.append(reinterpret_cast<const char*>(&v), 8);
  auto a = parse_npy(f64, "f64");
  ASSERT_TRUE(a.is_ok());
  auto f = npy_as_f32(a.value(), "f64");
  ASSERT_TRUE(f.is_ok());
  EXPECT_EQ(f.value()[0], 0.1f);
  std::string i64 = header_v1("{'descr': '<i8', 'fortran_order': False, 'shape': (1,), }") + std::string(8, '\0');
  EXPECT_FALSE(npy_as_f32(parse_npy(i64, "i64").value(), "i64").is_ok());
}

}  // namespace
}  // namespace i2a

namespace i2a {
namespace {

TEST(Npy, WriteLeavesNoTemporaryAndReportsAnUnwritableDirectory) {
  const auto dir = std::filesystem::temp_directory_path() / "i2a_npy_atomic";
  std::filesystem::create_directories(dir);
  const int64_t v = 42;
  ASSERT_TRUE(write_npy((dir / "a.npy").string(), NpyDtype::kI64, {1}, &v).is_ok());
  EXPECT_TRUE(std::filesystem::exists(dir / "a.npy"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.npy.tmp"));
  const Status st = write_npy((dir / "missing" / "b.npy").string(), NpyDtype::kI64, {1}, &v);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("cannot create file"), std::string::npos) << st.message();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace i2a
