#include "actiond/perception/clusterer.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace actiond::perception {

namespace {
// Largest dense grid (cells) we index; a wider cloud gets coarser cells (still correct, since a
// cell at least as large as the tolerance keeps every neighbour in the 27 cells around).
constexpr size_t kMaxCells = size_t(1) << 21;
}  // namespace

Clusterer::Clusterer(const ClusterParams& params, double leaf)
    : params_(params), tolerance_(float(params.tolerance_leaves * leaf)) {
  // Warm capacity (core/headroom.hpp): a frame's voxels above the floor (a VGA frame at 6 cm
  // has 5,000-12,000 voxels in all) and the cells of a room's worth of grid.
  constexpr size_t kWarmVoxels = size_t(1) << 14, kWarmCells = size_t(1) << 18;
  kept_.reserve(kWarmVoxels);
  for (auto* v : {&cell_of_, &order_, &parent_, &label_, &first_, &count_, &comp_, &occupied_, &cell_start_})
    v->reserve(kWarmVoxels + 1);
  for (auto* v : {&px_, &py_, &pz_}) v->reserve(kWarmVoxels);
  whole_.reserve(kWarmVoxels), clusters_.members.reserve(kWarmVoxels), clusters_.offsets.reserve(kWarmVoxels + 1);
  cursor_.reserve(kWarmVoxels + 1);
  grid_.assign(kWarmCells, -1);
}

uint32_t Clusterer::root(uint32_t i) {
  while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];  // path halving
  return i;
}

void Clusterer::unite(uint32_t a, uint32_t b) {
  a = root(a), b = root(b);
  if (a != b) parent_[a < b ? b : a] = a < b ? a : b;  // the root is the component's first point
}

// Does some point of cell a lie within the tolerance of some point of cell b? Unites what it
// finds. When both cells are already one component each (`whole`), the first close pair settles
// it; otherwise every pair is looked at.
void Clusterer::join_cells(uint32_t a, uint32_t b, bool whole) {
  const float tol2 = tolerance_ * tolerance_;
  for (uint32_t s = cell_start_[a]; s < cell_start_[a + 1]; ++s)
    for (uint32_t q = cell_start_[b]; q < cell_start_[b + 1]; ++q) {
      const float ex = px_[q] - px_[s], ey = py_[q] - py_[s], ez = pz_[q] - pz_[s];
      if (ex * ex + ey * ey + ez * ez > tol2) continue;
      unite(s, q);
      if (whole) return;
    }
}

// The components of cell c's own points, each pointed at its first point (the points are still
// their own roots here); true when they are one. A cell holds a handful of points (a 12 cm cell
// of 6 cm voxels: up to ~27, mostly 2-8): their close pairs go into 32-bit masks and each
// component grows by OR-ing the masks of its members, with no union-find traffic; larger cells
// (a finer leaf) take the pair loop.
bool Clusterer::join_within(uint32_t c) {
  const uint32_t b = cell_start_[c], e = cell_start_[c + 1], m = e - b;
  const float tol2 = tolerance_ * tolerance_;
  auto close = [&](uint32_t s, uint32_t q) {
    const float ex = px_[q] - px_[s], ey = py_[q] - py_[s], ez = pz_[q] - pz_[s];
    return ex * ex + ey * ey + ez * ez <= tol2;
  };
  if (m > 32) {
    for (uint32_t s = b; s < e; ++s)
      for (uint32_t q = s + 1; q < e; ++q)
        if (close(s, q)) unite(s, q);
    for (uint32_t s = b + 1; s < e; ++s)
      if (root(s) != root(b)) return false;
    return true;
  }
  uint32_t adj[32];
  for (uint32_t i = 0; i < m; ++i) adj[i] = 1u << i;
  for (uint32_t i = 0; i < m; ++i)
    for (uint32_t j = i + 1; j < m; ++j)
      if (close(b + i, b + j)) adj[i] |= 1u << j, adj[j] |= 1u << i;
  uint32_t left = m == 32 ? ~0u : (1u << m) - 1;
  bool one = true;
  while (left) {
    const uint32_t first = uint32_t(std::countr_zero(left));
    uint32_t comp = adj[first], done = 1u << first;
    for (uint32_t todo = comp & ~done; todo; todo = comp & ~done) {
      const uint32_t i = uint32_t(std::countr_zero(todo));
      comp |= adj[i], done |= 1u << i;
    }
    for (uint32_t bits = comp; bits; bits &= bits - 1)
      parent_[b + uint32_t(std::countr_zero(bits))] = b + first;
    left &= ~comp;
    one = one && left == 0;
  }
  return one;
}

const Clusters& Clusterer::cluster(const PointCloud& points) {
  // Points above the floor (and below max_height: ceilings and wall tops hold nobody).
  kept_.clear();
  const float zmin = float(params_.min_height), zmax = float(params_.max_height);
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t i = 0; i < points.size(); ++i) {
    const float z = points.z[i];
    if (!(z > zmin && z <= zmax) || !std::isfinite(points.x[i]) || !std::isfinite(points.y[i])) continue;
    kept_.push_back(i);
    lo[0] = std::min(lo[0], points.x[i]), hi[0] = std::max(hi[0], points.x[i]);
    lo[1] = std::min(lo[1], points.y[i]), hi[1] = std::max(hi[1], points.y[i]);
    lo[2] = std::min(lo[2], z), hi[2] = std::max(hi[2], z);
  }
  const size_t n = kept_.size();
  // Per-point and per-cell buffers grow with headroom (the number of voxels above the floor
  // changes every frame), so that they stop reallocating after warm-up.
  for (auto* v : {&cell_of_, &order_, &parent_, &label_, &first_, &count_, &comp_, &occupied_, &cell_start_})
    reserve_headroom(*v, n + 1);
  for (auto* v : {&px_, &py_, &pz_}) reserve_headroom(*v, n);
  reserve_headroom(whole_, n), reserve_headroom(clusters_.members, n);
  clusters_.offsets.assign(1, 0);
  clusters_.members.clear();
  if (n == 0) return clusters_;

  // A dense grid of tolerance-sized cells over the points' bounding box, with a border of empty
  // cells so that the neighbours of a cell need no bounds checks. grid_ maps a cell to its rank
  // among the occupied cells (or -1); it is all -1 between calls (only used cells are reset).
  float cell = tolerance_;
  size_t dim[3];
  for (;;) {
    for (int a = 0; a < 3; ++a) dim[a] = size_t((hi[a] - lo[a]) / cell) + 3;
    if (dim[0] * dim[1] * dim[2] <= kMaxCells) break;
    cell *= 1.5f;
  }
  const size_t cells = dim[0] * dim[1] * dim[2];
  if (grid_.size() < cells) grid_.assign(std::min(kMaxCells, cells + cells / 2), -1);
  const float inv = 1.0f / cell;
  const size_t sx = 1, sy = dim[0], sz = dim[0] * dim[1];
  cell_of_.resize(n);
  occupied_.clear();
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = kept_[k];
    const size_t g = (size_t((points.x[i] - lo[0]) * inv) + 1) * sx +
                     (size_t((points.y[i] - lo[1]) * inv) + 1) * sy +
                     (size_t((points.z[i] - lo[2]) * inv) + 1) * sz;
    if (grid_[g] < 0) grid_[g] = int32_t(occupied_.size()), occupied_.push_back(uint32_t(g));
    cell_of_[k] = uint32_t(grid_[g]);
  }
  // Counting sort by cell; the points are copied in that order so a cell's points are contiguous
  // (from here on a point is its sorted position s, kept_[order_[s]] is its index in `points`).
  const size_t nc = occupied_.size();
  cell_start_.assign(nc + 1, 0);
  for (size_t k = 0; k < n; ++k) ++cell_start_[cell_of_[k] + 1];
  for (size_t c = 0; c < nc; ++c) cell_start_[c + 1] += cell_start_[c];
  count_.assign(cell_start_.begin(), cell_start_.end() - 1);  // write cursors
  order_.resize(n), px_.resize(n), py_.resize(n), pz_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const uint32_t s = count_[cell_of_[k]]++, i = kept_[k];
    order_[s] = uint32_t(k), px_[s] = points.x[i], py_[s] = points.y[i], pz_[s] = points.z[i];
  }

  // Union-find over the sorted points: pairs within a cell first, then each cell with its 13
  // "forward" neighbours (every neighbouring pair of cells once).
  parent_.resize(n);
  for (size_t s = 0; s < n; ++s) parent_[s] = uint32_t(s);
  whole_.resize(nc);
  for (size_t c = 0; c < nc; ++c) whole_[c] = join_within(uint32_t(c));
  ptrdiff_t forward[13];
  int f = 0;
  for (int dz = 0; dz <= 1; ++dz)
    for (int dy = dz ? -1 : 0; dy <= 1; ++dy)
      for (int dx = (dz || dy) ? -1 : 0; dx <= 1; ++dx)
        if (dx || dy || dz) forward[f++] = dx * ptrdiff_t(sx) + dy * ptrdiff_t(sy) + dz * ptrdiff_t(sz);
  for (size_t c = 0; c < nc; ++c) {
    const uint32_t first = cell_start_[c];
    for (ptrdiff_t off : forward) {
      const int32_t o = grid_[size_t(ptrdiff_t(occupied_[c]) + off)];
      if (o < 0) continue;
      const bool whole = whole_[c] && whole_[size_t(o)];
      // Two cells that are each one component and already the same one: nothing to learn.
      if (whole && root(first) == root(cell_start_[size_t(o)])) continue;
      join_cells(uint32_t(c), uint32_t(o), whole);
    }
  }
  for (uint32_t g : occupied_) grid_[g] = -1;
  // Flatten: a parent is never after its child (unite() and path halving point to smaller
  // positions), so one ascending pass leaves every point pointing at its root.
  for (size_t s = 0; s < n; ++s) parent_[s] = parent_[parent_[s]];

  // Components with their sizes; keep those within the limits, ordered by their first point in
  // `points`, members in the order of `points` (as a scan over the points would give them).
  label_.resize(n);  // by original rank k: the sorted position of point kept_[k]
  for (size_t s = 0; s < n; ++s) label_[order_[s]] = uint32_t(s);
  // Relabel the roots by the first original rank in the component.
  first_.assign(n, UINT32_MAX);
  count_.assign(n, 0);
  for (size_t k = 0; k < n; ++k) {
    const uint32_t r = parent_[label_[k]];
    if (first_[r] == UINT32_MAX) first_[r] = uint32_t(k);
    ++count_[r];
  }
  const uint32_t none = UINT32_MAX;
  comp_.assign(n, none);  // by first original rank: the output cluster index
  uint32_t next = 0;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t r = parent_[label_[k]];
    if (first_[r] != k) continue;
    if (count_[r] >= uint32_t(params_.min_points) && count_[r] <= uint32_t(params_.max_points)) {
      comp_[k] = next++;
      clusters_.offsets.push_back(clusters_.offsets.back() + count_[r]);
    }
  }
  clusters_.members.resize(clusters_.offsets.back());
  cursor_.assign(clusters_.offsets.begin(), clusters_.offsets.end());
  for (size_t k = 0; k < n; ++k) {
    const uint32_t l = comp_[first_[parent_[label_[k]]]];
    if (l != none) clusters_.members[cursor_[l]++] = kept_[k];
  }
  return clusters_;
}

}  // namespace actiond::perception
