// PLY reader/writer: the three encodings, skipped elements and properties,
// round trip, and one named error per kind of bad file.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "goal/ply_io.h"

namespace i2a::goal {
namespace {

std::string header(const std::string& format, int n, const std::string& props) {
  return "ply\nformat " + format + " 1.0\ncomment test\nelement vertex " + std::to_string(n) + "\n" + props + "end_header\n";
}

template <typename T>
void put(std::string* s, T v, bool big = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s->append(b, sizeof(T));
}

TEST(PlyIo, AsciiWithColorsAndFaces) {
  const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float nx\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                           "0 0 0 255 0 0 1\n1 0 0 0 255 0 1\n0 1 0.5 0 0 255 1\n3 0 1 2\n";
  Result<PointCloud> r = parse_ply(text, "t");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 3u);
  EXPECT_TRUE(r.value().has_colors());
  EXPECT_DOUBLE_EQ(r.value().points[2].z(), 0.5);
  EXPECT_EQ(r.value().colors[1][1], 255);
}

TEST(PlyIo, BinaryLittleAndBigEndianAgree) {
  for (bool big : {false, true}) {
    std::string s = header(big ? "binary_big_endian" : "binary_little_endian", 2,
                           "property double x\nproperty double y\nproperty double z\nproperty short extra\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n");
    for (int i = 0; i < 2; ++i) {
      put<double>(&s, 1.5 + i, big);
      put<double>(&s, -2.0, big);
      put<double>(&s, 0.25 * i, big);
      put<int16_t>(&s, 7, big);
      s += static_cast<char>(10 * i);
      s += static_cast<char>(20);
      s += static_cast<char>(30);
    }
    Result<PointCloud> r = parse_ply(s, "t");
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    ASSERT_EQ(r.value().size(), 2u);
    EXPECT_DOUBLE_EQ(r.value().points[1].x(), 2.5);
    EXPECT_DOUBLE_EQ(r.value().points[1].z(), 0.25);
    EXPECT_EQ(r.value().colors[1][0], 10);
  }
}

TEST(PlyIo, FloatColorsAreScaled) {
  const std::string text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                           "property float red\nproperty float green\nproperty float blue\nend_header\n0 0 0 1.0 0.5 0\n";
  Result<PointCloud> r = parse_ply(text, "t");
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r.value().colors[0][0], 255);
  EXPECT_EQ(r.value().colors[0][1], 128);
}

TEST(PlyIo, RoundTripIsExact) {
  PointCloud c;
  c.push_back({0.1, -0.2, 1e-17}, {1, 2, 3});
  c.push_back({123456.789, 0.0, -3.0}, {255, 0, 128});
  Result<PointCloud> r = parse_ply(serialize_ply(c), "rt");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r.value().points[i], c.points[i]);
    EXPECT_EQ(r.value().colors[i], c.colors[i]);
  }
}

struct BadCase {
  const char* what;
  std::string bytes;
  const char* expect;  // substring of the error
};

TEST(PlyIo, NamedErrors) {
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  std::string truncated = header("binary_little_endian", 3, xyz);
  put<float>(&truncated, 1.0f);
  std::string nan_body = header("binary_little_endian", 1, xyz);
  put<float>(&nan_body, 1.0f);
  put<float>(&nan_body, std::numeric_limits<float>::quiet_NaN());
  put<float>(&nan_body, 1.0f);
  const BadCase cases[] = {
      {"magic", "plx\nformat ascii 1.0\n", "missing 'ply' magic"},
      {"no end", "ply\nformat ascii 1.0\nelement vertex 1\n", "no 'end_header'"},
      {"format", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format"},
      {"version", "ply\nformat ascii 2.0\nend_header\n", "expected 'format <type> 1.0'"},
      {"type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown property type"},
      {"no vertex", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int i\nend_header\n", "no 'vertex' element"},
      {"empty", header("ascii", 0, xyz), "vertex count is 0"},
      {"no z", header("ascii", 1, "property float x\nproperty float y\n") + "1 2\n", "lacks one of the properties x, y, z"},
      {"huge", header("binary_little_endian", 1000000000, xyz), "exceeds the limit"},
      {"truncated", truncated, "truncated binary data"},
      {"ascii short", header("ascii", 2, xyz) + "1.000 2.000 3.000\n4.000 5.000\n", "truncated ASCII data"},
      {"ascii count", header("ascii", 9, xyz) + "1 2 3\n", "does not fit in"},
      {"ascii word", header("ascii", 1, xyz) + "1 two 3\n", "bad number 'two'"},
      {"nan", nan_body, "non-finite coordinate"},
      {"duplicate", header("ascii", 1, xyz + "property float x\n") + "1 2 3 4\n", "appears twice"},
      {"list xyz", header("ascii", 1, "property list uchar float x\nproperty float y\nproperty float z\n") + "1 1 2 3\n", "is a list"},
  };
  for (const BadCase& c : cases) {
    Result<PointCloud> r = parse_ply(c.bytes, "bad.ply");
    ASSERT_FALSE(r.is_ok()) << c.what;
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos) << c.what << ": " << r.status().message();
    EXPECT_NE(r.status().message().find("bad.ply"), std::string::npos) << c.what;
  }
}

TEST(PlyIo, MissingFileIsAnError) {
  Result<PointCloud> r = read_ply("/nonexistent/dir/cloud.ply");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace i2a::goal
