#pragma once
// Z = C X for a column-major C (k x d), X (d x v, column-major) and Z (k x v): the products that
// stream a large model matrix per frame (the PCA projection, the kernel ridge's training
// samples), compiled for AVX-512, AVX2 and baseline x86-64 and picked at load time, since the
// portable build's Eigen is limited to SSE2.
namespace actiond::recognition {

void multiply_columns(const float* c, int k, int d, const float* x, int v, float* z);

}  // namespace actiond::recognition
