// 4x4 matrices as text: the pose and extrinsic files of the release
// (numpy.savetxt / loadtxt layout: four rows of four whitespace-separated
// numbers, row-major; blank lines and '#' comments are ignored; commas are
// accepted as separators).
//
// parse_matrix4_text() only parses; check_rigid() then verifies that the
// matrix is a rigid transform (finite, R orthonormal within `tol`, det(R) = +1,
// last row 0 0 0 1) and names the violation. Both return errors as values.
#pragma once

#include <string>
#include <string_view>

#include <Eigen/Core>

#include "common/status.h"

namespace i2a::goal {

Result<Eigen::Matrix4d> parse_matrix4_text(std::string_view text, const std::string& name);
Result<Eigen::Matrix4d> read_matrix4(const std::string& path);

// tol bounds max |R^T R - I| and |det R - 1| (default accepts the 6-8 digits
// numpy.savetxt writes).
Status check_rigid(const Eigen::Matrix4d& m, const std::string& name, double tol = 1e-4);

// 17 significant digits per entry, so that read(format(m)) == m exactly.
std::string format_matrix4(const Eigen::Matrix4d& m);

}  // namespace i2a::goal
