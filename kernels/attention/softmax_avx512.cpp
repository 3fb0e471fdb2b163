// AVX-512 softmax (softmax.h): the shared vector body with 16 float lanes,
// built with -mavx512f; the same bits as softmax_rows_scalar.
#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_vector.inc"

namespace i2a::kernels {

void softmax_rows_avx512(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  softmax_rows_vector<16>(x, n, ld, row_begin, row_end);
}

}  // namespace i2a::kernels
