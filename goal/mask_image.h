// Binary object masks (anchor, action object) for an image of known size.
//
// Accepted files: RGBA or gray+alpha PNGs (object = alpha > 128, the
// release's rule), single-channel 8- or 16-bit masks (object = value above
// half range, i.e. 0/255 masks), and 3-channel images whose channels are
// equal everywhere (a gray mask saved as RGB). A mask whose size differs
// from the image but has the same aspect ratio (the release's 512x512 masks
// of 1024x1024 or 256x256 views) is resampled with centre-sampled nearest
// neighbour; any other size is an error. An empty mask is an error. The
// result is CV_8UC1 with 0 / 1 values at the image's size.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "common/status.h"

namespace i2a::goal {

struct MaskImage {
  cv::Mat mask;                 // CV_8UC1, 1 = object, image size
  int source_width = 0;         // size of the file before resampling
  int source_height = 0;
  bool resampled = false;
  size_t count = 0;             // number of object pixels after resampling
};

// `what` names the mask in errors ("anchor mask").
Result<MaskImage> mask_from_image(const cv::Mat& raw, int width, int height, const std::string& name, const std::string& what);
Result<MaskImage> load_mask(const std::string& path, int width, int height, const std::string& what);

}  // namespace i2a::goal
