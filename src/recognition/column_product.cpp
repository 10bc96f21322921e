#include "column_product.hpp"

#include <algorithm>
#include <cstddef>

namespace actiond::recognition {

// C is read once for all v columns: a projection streams the whole of C (128 x 6048 floats of a
// DMM-HOG model are 3 MB, more than the L2 cache), so three test views in one pass cost half of
// three matrix-vector products.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void multiply_columns(const float* __restrict c, int k, int d, const float* __restrict x, int v, float* __restrict z) {
  std::fill(z, z + size_t(k) * size_t(v), 0.f);
  for (int j = 0; j < d; ++j) {
    const float* col = c + size_t(j) * size_t(k);
    for (int s = 0; s < v; ++s) {
      const float a = x[size_t(s) * size_t(d) + size_t(j)];
      float* out = z + size_t(s) * size_t(k);
      for (int i = 0; i < k; ++i) out[i] += col[i] * a;
    }
  }
}

}  // namespace actiond::recognition
