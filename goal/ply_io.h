// PLY point clouds: reader for ASCII, binary little- and big-endian files, and
// a binary little-endian writer.
//
// The reader takes the `vertex` element's x, y, z (any scalar type) and, when
// present, red, green, blue (uchar as is; float/double in [0, 1] scaled to
// 0..255). Other properties and other elements (faces, list properties) are
// skipped. It rejects, with a message naming the file and the problem: a bad
// magic or format line, unknown types, a missing x/y/z, a vertex count of
// zero or one larger than the file can hold, truncated data, unparsable ASCII
// numbers and non-finite coordinates. Coordinates are returned in the file's
// own frame and units; the reader allocates only after the size checks.
#pragma once

#include <string>
#include <string_view>

#include "common/status.h"
#include "goal/point_cloud.h"

namespace i2a::goal {

// Parses a whole PLY image held in memory; `name` only labels errors.
Result<PointCloud> parse_ply(std::string_view bytes, const std::string& name);
Result<PointCloud> read_ply(const std::string& path);

// Serialises as binary_little_endian: double x, y, z and, if the cloud has
// colours, uchar red, green, blue (the layout Open3D writes).
std::string serialize_ply(const PointCloud& cloud);

}  // namespace i2a::goal
