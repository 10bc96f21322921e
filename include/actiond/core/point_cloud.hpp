#pragma once
// A coloured point cloud as structure of arrays (x, y, z, r, g, b). Organised clouds keep the
// image layout (width x height, invalid points NaN); unorganised clouds have height 1.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace actiond {

struct PointCloud {
  std::vector<float> x, y, z;
  std::vector<uint8_t> r, g, b;
  int width = 0;   // columns (organised) or size (unorganised)
  int height = 1;  // rows; 1 = unorganised

  size_t size() const { return x.size(); }
  bool empty() const { return x.empty(); }
  bool organised() const { return height > 1; }
  size_t index(int row, int col) const { return size_t(row) * width + col; }
  bool valid(size_t i) const { return std::isfinite(z[i]); }
  Eigen::Vector3f point(size_t i) const { return {x[i], y[i], z[i]}; }

  void clear() {
    x.clear(), y.clear(), z.clear(), r.clear(), g.clear(), b.clear();
    width = 0, height = 1;
  }
  // Keeps capacity, so a reused cloud allocates nothing after warm-up.
  void resize(size_t n) {
    x.resize(n), y.resize(n), z.resize(n), r.resize(n), g.resize(n), b.resize(n);
  }
  void reserve(size_t n) {
    x.reserve(n), y.reserve(n), z.reserve(n), r.reserve(n), g.reserve(n), b.reserve(n);
  }
  size_t capacity() const { return x.capacity(); }  // reserve() keeps the six equal
  void push_back(float px, float py, float pz, uint8_t pr, uint8_t pg, uint8_t pb) {
    x.push_back(px), y.push_back(py), z.push_back(pz);
    r.push_back(pr), g.push_back(pg), b.push_back(pb);
    if (height == 1) width = int(x.size());
  }
  void set(size_t i, float px, float py, float pz, uint8_t pr, uint8_t pg, uint8_t pb) {
    x[i] = px, y[i] = py, z[i] = pz, r[i] = pr, g[i] = pg, b[i] = pb;
  }
};

}  // namespace actiond
