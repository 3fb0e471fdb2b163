#include "goal/matrix_text.h"

#include <Eigen/LU>

#include "goal/file_io.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace i2a::goal {
namespace {

Status fail(const std::string& name, const std::string& what) {
  return Status::error("matrix file '" + name + "': " + what);
}

}  // namespace

Result<Eigen::Matrix4d> parse_matrix4_text(std::string_view text, const std::string& name) {
  if (text.size() > (1 << 16)) return fail(name, "larger than 64 KiB, not a 4x4 matrix");
  std::vector<std::vector<double>> rows;
  size_t line_begin = 0;
  int line_no = 0;
  while (line_begin <= text.size()) {
    size_t line_end = text.find('\n', line_begin);
    if (line_end == std::string_view::npos) line_end = text.size();
    std::string line(text.substr(line_begin, line_end - line_begin));
    line_begin = line_end + 1;
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    for (char& c : line) {
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    }
    std::vector<double> row;
    const char* p = line.c_str();
    while (true) {
      while (*p == ' ') ++p;
      if (*p == '\0') break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p) return fail(name, "line " + std::to_string(line_no) + ": not a number near '" + std::string(p).substr(0, 16) + "'");
      if (*end != ' ' && *end != '\0') return fail(name, "line " + std::to_string(line_no) + ": not a number near '" + std::string(p).substr(0, 16) + "'");
      if (!std::isfinite(v)) return fail(name, "line " + std::to_string(line_no) + ": non-finite value");
      row.push_back(v);
      if (row.size() > 4) return fail(name, "line " + std::to_string(line_no) + ": more than 4 numbers");
      p = end;
    }
    if (row.empty()) continue;
    if (row.size() != 4) return fail(name, "line " + std::to_string(line_no) + ": expected 4 numbers, got " + std::to_string(row.size()));
    rows.push_back(row);
    if (rows.size() > 4) return fail(name, "more than 4 rows");
  }
  if (rows.size() != 4) return fail(name, "expected 4 rows of 4 numbers, got " + std::to_string(rows.size()) + " rows");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = rows[static_cast<size_t>(r)][static_cast<size_t>(c)];
  }
  return m;
}

Result<Eigen::Matrix4d> read_matrix4(const std::string& path) {
  std::string bytes;
  const Status st = read_file_bytes(path, size_t{1} << 16, &bytes);
  if (!st.is_ok()) return Status::error("matrix file " + st.message());
  return parse_matrix4_text(bytes, path);
}

Status check_rigid(const Eigen::Matrix4d& m, const std::string& name, double tol) {
  if (!m.allFinite()) return fail(name, "non-finite entry");
  const Eigen::RowVector4d last = m.row(3);
  if (std::abs(last(0)) > tol || std::abs(last(1)) > tol || std::abs(last(2)) > tol || std::abs(last(3) - 1.0) > tol) {
    return fail(name, "last row must be 0 0 0 1");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "rotation block is not orthonormal: max |R^T R - I| = %.3g (tolerance %.1g); a scaled or sheared pose is not rigid", ortho, tol);
    return fail(name, buf);
  }
  const double det = r.determinant();
  if (std::abs(det - 1.0) > tol) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "rotation block has determinant %.6f, expected +1 (a reflection is not a rigid motion)", det);
    return fail(name, buf);
  }
  return Status::ok();
}

std::string format_matrix4(const Eigen::Matrix4d& m) {
  std::string out;
  char buf[40];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.17g", m(r, c));
      if (c > 0) out += ' ';
      out += buf;
    }
    out += '\n';
  }
  return out;
}

}  // namespace i2a::goal
