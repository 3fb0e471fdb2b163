// Body of the vector unnormalised-softmax variants (contract in
// softmax_exp.h), included after softmax_vector.inc (Vec, load, store,
// row_max) inside the same anonymous namespace, with `fmadd(a, b, c)` for
// Vec<W>::F defined by the including file as the ISA's fused multiply-add.
// The same bits as softmax_exp_f32_fma_lanes16_scalar:
//  - e_j: exp_nonpositive_fma's operations lane by lane (each FMA one
//    correctly rounded operation on every ISA, the other operations plain);
//  - the sum: the contract's 16 lanes are 16 / W vectors; vector a of each
//    16-float block adds into accumulator a, so lane j % 16 still sees its
//    elements in j order; the row's tail in zero-padded vectors (adding +0
//    to a sum of non-negative values changes nothing); the tree on the 16
//    lanes in scalar code.
namespace {

template <int W>
inline typename Vec<W>::F exp_nonpositive_fma_v(typename Vec<W>::F x) {
  using F = typename Vec<W>::F;
  using I = typename Vec<W>::I;
  using namespace i2a::kernels::exp_fma_constants;
  const F zero = {};
  const F lo = zero + kLo;
  const I below = x < lo;
  const F clamped = below ? lo : x;
  const F t = fmadd(clamped, zero + kLog2e, zero + kShifter);
  const F n = t - kShifter;
  F r = fmadd(n, zero + kMinusLn2Hi, clamped);
  r = fmadd(n, zero + kMinusLn2Lo, r);
  F p = zero + kP0;
  p = fmadd(p, r, zero + kP1);
  p = fmadd(p, r, zero + kP2);
  p = fmadd(p, r, zero + kP3);
  p = fmadd(p, r, zero + kP4);
  p = fmadd(p, r, zero + kP5);
  const F er = fmadd(p, r * r, r) + 1.0f;
  const I e = __builtin_convertvector(n, I) + 127;
  const I bits = e << 23;
  F scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  const F y = er * scale;
  return below ? zero : y;
}

template <int W>
void softmax_exp_rows_vector(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end, float* inv_sum) {
  using F = typename Vec<W>::F;
  constexpr int kVecs = 16 / W;
  static_assert(kVecs * W == 16, "the contract's 16 lanes must be whole vectors");
  for (int64_t r = row_begin; r < row_end; ++r) {
    float* row = x + r * ld;
    const F mx = F{} + row_max<W>(row, n);
    F acc[kVecs] = {};
    int64_t k = 0;
    for (; k + 16 <= n; k += 16)
      for (int a = 0; a < kVecs; ++a) {
        const F e = exp_nonpositive_fma_v<W>(load<W>(row + k + a * W) - mx);
        store<W>(row + k + a * W, e);
        acc[a] += e;
      }
    if (k < n) {
      float tail[16] = {};
      const int64_t rest = n - k;
      std::memcpy(tail, row + k, static_cast<size_t>(rest) * sizeof(float));
      for (int a = 0; a < kVecs; ++a) store<W>(tail + a * W, exp_nonpositive_fma_v<W>(load<W>(tail + a * W) - mx));
      for (int64_t j = rest; j < 16; ++j) tail[j] = 0.0f;
      for (int a = 0; a < kVecs; ++a) acc[a] += load<W>(tail + a * W);
      std::memcpy(row + k, tail, static_cast<size_t>(rest) * sizeof(float));
    }
    float lane[16];
    std::memcpy(lane, acc, sizeof(lane));
    for (int i = 0; i < 8; ++i) lane[i] += lane[i + 8];
    for (int i = 0; i < 4; ++i) lane[i] += lane[i + 4];
    for (int i = 0; i < 2; ++i) lane[i] += lane[i + 2];
    inv_sum[r] = 1.0f / (lane[0] + lane[1]);
  }
}

}  // namespace
