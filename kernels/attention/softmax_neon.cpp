// NEON softmax (softmax.h): the shared vector body with 4 float lanes, eight
// rows' sums interleaved; the same bits as softmax_rows_scalar.
#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_vector.inc"

namespace i2a::kernels {

void softmax_rows_neon(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  softmax_rows_vector<4>(x, n, ld, row_begin, row_end);
}

}  // namespace i2a::kernels
