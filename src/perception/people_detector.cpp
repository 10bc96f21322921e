#include "actiond/perception/people_detector.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace actiond::perception {

namespace {
float floor_gap(const Eigen::AlignedBox3f& a, const Eigen::AlignedBox3f& b) {
  const float dx = std::max({0.0f, a.min().x() - b.max().x(), b.min().x() - a.max().x()});
  const float dy = std::max({0.0f, a.min().y() - b.max().y(), b.min().y() - a.max().y()});
  return std::hypot(dx, dy);
}
constexpr float kBin = 0.1f;  // metres per height bin of the vertical coverage
// Cells around a head that must be lower by head_drop (a person seen from any side shows at
// least this much shoulder; the back corner of a cupboard shows fewer).
constexpr int kMinShoulderCells = 5;
// A person seen from the side, close to the camera, has the shoulders under the head window
// (0.15 m) and few cells beyond it: the head is then accepted when the whole disk up to the
// ring's edge has at least this many cells lower by head_drop, half of its cells, and the
// window at least this many cells (an arm or a fragment of an occluded person has fewer;
// 6-person scene seed 1: recall 0.947 -> 0.984, most of the misses were such side views).
constexpr int kSideViewCells = 12;
// A person's highest 10 cm is a head (or a raised hand): at most ~0.06 m^2 from above, twice that
// for two heads in one merged segment. A furniture top (a cupboard's 2.1 m flat top looks like a
// head to the height rules) is far larger; such a segment is no person.
constexpr float kTopBand = 0.10f, kMaxTopArea = 0.15f;
constexpr uint8_t kTop = 1, kBottom = 2;  // edge_ flags
// The lower cells around a head may lean to one side this much at most (lower_on_both_sides).
constexpr float kMaxShoulderImbalance = 0.85f;
// Below kLowBody x the head's height (the hips), a person's voxels lie within kLowReach of the
// head on the floor (within_low_reach).
constexpr float kLowBody = 0.5f, kLowReach = 0.6f;
constexpr float kMaxCutWidth = 1.0f;
// Heads of two people are at least this far apart (shoulder to shoulder); a raised hand is nearer.
constexpr float kHeadSpacing = 0.4f;
constexpr float kCutHead = 2.0f;  // heads_[k].w() of a head above the image (real heads: their imbalance)
// A person lying on the floor (a fall): no head above shoulders, top 0.25-0.6 m, 0.9-2.6 m long
// on the floor (curled on a side to stretched out, arms ahead; desk objects of the real pcd-desk
// frames are 0.5-0.75 m). Taken only within kLyingReach of a
// confirmed track that no upright person takes this frame (the person who was standing there a
// moment ago went down: a fall pivots the body about the feet, so the track's last position,
// mid-fall, is up to a body length from where they lie); a bag or a low table is then no person.
constexpr float kLyingMaxTop = 0.75f, kLyingMinLength = 0.9f, kLyingMaxLength = 2.6f, kLyingMaxWidth = 1.2f;
constexpr float kLyingReach = 1.5f;
}  // namespace

PeopleDetector::PeopleDetector(const PerceptionParams& params)
    : params_(params), flow_filter_(params.voxel.flow_leaf) {
  // Warm capacity (core/headroom.hpp): kWarmPeople detections in the pool, each with room for
  // kWarmPixels full-resolution pixels (a person 2 m from a VGA camera covers about 170 x 340)
  // and a flow cloud of kWarmPoints points; the flow-resolution filter ready for such a person
  // (a box of 2 x 2 x 2.2 m at the flow leaf: arms out, or two people merged for a moment).
  constexpr size_t kWarmPixels = size_t(1) << 16;
  const double leaf = params_.voxel.flow_leaf;
  const size_t box_cells = size_t(std::ceil(2.0 / leaf) * std::ceil(2.0 / leaf) * std::ceil(2.2 / leaf));
  largest_pixels_ = kWarmPixels, largest_cloud_ = kWarmPoints;
  flow_filter_.reserve(kWarmPixels, box_cells);
  person_points_.reserve(kWarmPixels);
  detections_.reserve(2 * kWarmPeople), spare_.reserve(2 * kWarmPeople + 16);
  spare_.resize(kWarmPeople);
  for (Detection& d : spare_) d.pixels.reserve(kWarmPixels), d.cloud.reserve(kWarmPoints);
  heads_.reserve(4 * kWarmPeople);
  constexpr size_t kWarmVoxels = size_t(1) << 14;  // a VGA frame's 6 cm voxels, with room
  edge_.reserve(kWarmVoxels), top_.reserve(kWarmVoxels), group_.reserve(kWarmVoxels), head_of_.reserve(kWarmVoxels);
  height_map_.reserve(size_t(128) * 128);  // a cluster's floor plan at 6 cm: 7.7 m square
  // Segments: one per head and one fragment per cluster (furniture makes clusters too).
  largest_cluster_ = 2048;
  segments_.resize(8 * kWarmPeople);
  for (Segment& sg : segments_) sg.members.reserve(largest_cluster_ + largest_cluster_ / 2);
}

float PeopleDetector::min_height_at(const Eigen::Vector2f& xy, std::span<const Eigen::Vector2f> hints) const {
  const float r2 = float(params_.detector.track_radius * params_.detector.track_radius);
  for (const auto& h : hints)
    if ((h - xy).squaredNorm() <= r2) return float(params_.detector.min_height_near_track);
  return float(params_.detector.min_height);
}

void PeopleDetector::measure(const PointCloud& ground, Segment& s,
                             std::span<const Eigen::Vector2f> hints) const {
  const DetectorParams& dp = params_.detector;
  s.box.setEmpty();
  s.top = -std::numeric_limits<float>::infinity();
  uint32_t bins = 0;
  const float base = float(params_.cluster.min_height);
  for (uint32_t i : s.members) {
    const Eigen::Vector3f p = ground.point(i);
    s.box.extend(p);
    if (p.z() > s.top) s.top = p.z(), s.head = p.head<2>();
    const int b = int((p.z() - base) / kBin);
    if (b >= 0 && b < 32) bins |= 1u << b;
  }
  const Eigen::Vector3f ext = s.box.sizes();
  const float width = std::max(ext.x(), ext.y());
  const bool size_ok = s.members.size() >= size_t(dp.min_points) && s.top <= dp.max_height &&
                       width >= dp.min_width && width <= dp.max_width;
  if (s.cut) {
    // Cut by the top of the image (thesis 3.1's detector needs the head; a person close to the
    // camera has it above the view): the visible part must stand on the floor or reach the
    // bottom of the image too, be tall enough, and fill the height bins it spans.
    const int b0 = std::clamp(int((s.box.min().z() - base) / kBin), 0, 31);
    const int b1 = std::clamp(int(std::ceil((s.top - base) / kBin)), b0 + 1, 32);
    const uint32_t span = (b1 == 32 ? ~0u : ((1u << b1) - 1)) & ~((1u << b0) - 1);
    s.coverage = float(std::popcount(bins & span)) / float(b1 - b0);
    // Its floor extent is a body's below the shoulders (arms down, as a person this close to
    // the camera holds them): not a section of wall cut by the image top.
    s.person = size_ok && width <= kMaxCutWidth && (s.box.min().z() <= dp.cut_max_bottom || s.cut_bottom) &&
               s.top >= dp.cut_min_top && ext.z() >= dp.cut_min_extent && s.coverage >= dp.min_vertical_coverage;
    return;
  }
  const int total = std::clamp(int(std::ceil((s.top - base) / kBin)), 1, 32);
  s.coverage = float(std::popcount(bins & (total == 32 ? ~0u : ((1u << total) - 1)))) / float(total);
  size_t top_cells = 0;
  for (uint32_t i : s.members) top_cells += ground.z[i] >= s.top - kTopBand;
  const float leaf = float(params_.voxel.detection_leaf);
  const bool head_sized_top = float(top_cells) * leaf * leaf <= kMaxTopArea;
  s.person = size_ok && head_sized_top && s.top >= min_height_at(s.head, hints) &&
             s.coverage >= dp.min_vertical_coverage;
}

// Pseudo-heads of people cut by the top of the image: the cluster's voxels seen in the top rows,
// grouped on the floor (single link, 2 leaves); a group of shoulder width stands for a head
// above the view, at the group's floor position and its highest voxel.
void PeopleDetector::add_cut_heads(const PointCloud& ground, std::span<const uint32_t> cluster) {
  const DetectorParams& dp = params_.detector;
  top_.clear();
  for (uint32_t i : cluster)
    if (edge_[i] & kTop) top_.push_back(i);
  if (top_.size() < 3) return;
  const float link2 = float(4 * params_.voxel.detection_leaf * params_.voxel.detection_leaf);
  reserve_headroom(group_, top_.size());
  group_.assign(top_.size(), -1);
  int groups = 0;
  for (size_t a = 0; a < top_.size(); ++a) {
    if (group_[a] >= 0) continue;
    group_[a] = groups;
    for (size_t q = a; q < top_.size(); ++q) {  // grows the group breadth first over top_
      if (group_[q] != groups) continue;
      const Eigen::Vector2f pq(ground.x[top_[q]], ground.y[top_[q]]);
      for (size_t b = a + 1; b < top_.size(); ++b)
        if (group_[b] < 0 && (Eigen::Vector2f(ground.x[top_[b]], ground.y[top_[b]]) - pq).squaredNorm() <= link2)
          group_[b] = groups;
    }
    ++groups;
  }
  for (int g = 0; g < groups; ++g) {
    Eigen::Vector2f sum = Eigen::Vector2f::Zero(), lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    float top = -INFINITY;
    int n = 0;
    for (size_t k = 0; k < top_.size(); ++k) {
      if (group_[k] != g) continue;
      const Eigen::Vector2f p(ground.x[top_[k]], ground.y[top_[k]]);
      sum += p, lo = lo.cwiseMin(p), hi = hi.cwiseMax(p), top = std::max(top, ground.z[top_[k]]), ++n;
    }
    const float band = (hi - lo).maxCoeff();
    if (n >= 3 && band >= dp.cut_min_band && band <= dp.cut_max_band && top <= dp.max_height) {
      const Eigen::Vector2f c = sum / float(n);
      heads_.emplace_back(c.x(), c.y(), top, kCutHead);
    }
  }
}

// Below the hips a body reaches little farther from its head than a stride or a seated thigh
// (0.6 m); the arms, higher up, reach person_radius. A table or a chair seat beside a person
// within person_radius of the head is not theirs.
bool PeopleDetector::within_low_reach(float d2, float z, float head_top) const {
  return z >= kLowBody * head_top || d2 <= kLowReach * kLowReach;
}

// How much the cells around (cx, cy) lower than `below` lean to one side (0 = all around, 1 = one
// direction): a head has
// shoulders left and right of it (and chest and back), whichever way the person faces. The top
// edge of a wall that rises away from the camera (a wall cut by the top of the image, seen at an
// angle) and a hand raised beside the head have their lower cells on one side only (the wall's
// near part, the head and shoulder): the mean of the unit vectors towards those cells is then
// long (a line gives 1, a 60 degree sector 0.95; a person seen from the front, whose visible
// surface is the front half only, 0.25-0.75).
float PeopleDetector::shoulder_imbalance(int cx, int cy, int w, int h, int ring, float below) const {
  float sx = 0, sy = 0;
  int n = 0;
  for (int dy = -ring; dy <= ring; ++dy)
    for (int dx = -ring; dx <= ring; ++dx) {
      const int nx = cx + dx, ny = cy + dy, d2 = dx * dx + dy * dy;
      if (d2 == 0 || d2 > ring * ring || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      const float u = height_map_[size_t(ny) * w + nx];
      if (u == -std::numeric_limits<float>::infinity() || u > below) continue;
      const float inv = 1.0f / std::sqrt(float(d2));
      sx += dx * inv, sy += dy * inv, ++n;
    }
  return n > 0 ? std::hypot(sx, sy) / float(n) : 1.0f;
}

// Head-based sub-clustering (Munaro et al.; PCL HeadBasedSubclustering): local maxima of the
// height map at least head_min_distance apart are heads; every voxel goes to the nearest head.
void PeopleDetector::split_by_heads(const PointCloud& ground, std::span<const uint32_t> cluster,
                                    std::span<const Eigen::Vector2f> hints) {
  const DetectorParams& dp = params_.detector;
  const float cell = float(params_.voxel.detection_leaf);
  float x0 = std::numeric_limits<float>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  for (uint32_t i : cluster) {
    x0 = std::min(x0, ground.x[i]), x1 = std::max(x1, ground.x[i]);
    y0 = std::min(y0, ground.y[i]), y1 = std::max(y1, ground.y[i]);
  }
  const int w = std::min(400, int((x1 - x0) / cell) + 1), h = std::min(400, int((y1 - y0) / cell) + 1);
  const float ninf = -std::numeric_limits<float>::infinity();
  reserve_headroom(height_map_, size_t(w) * h);
  height_map_.assign(size_t(w) * h, ninf);
  auto cell_of = [&](float x, float y) {
    const int cx = std::clamp(int((x - x0) / cell), 0, w - 1),
              cy = std::clamp(int((y - y0) / cell), 0, h - 1);
    return cy * w + cx;
  };
  for (uint32_t i : cluster) {
    float& m = height_map_[cell_of(ground.x[i], ground.y[i])];
    m = std::max(m, ground.z[i]);
  }
  const int win = std::max(1, int(std::ceil(dp.head_window / cell)));
  const int ring = 2 * win;
  heads_.clear();
  for (int cy = 0; cy < h; ++cy)
    for (int cx = 0; cx < w; ++cx) {
      const float v = height_map_[cy * w + cx];
      if (v == ninf) continue;
      const Eigen::Vector2f xy(x0 + (cx + 0.5f) * cell, y0 + (cy + 0.5f) * cell);
      if (v < min_height_at(xy, hints) || v > dp.max_height + 0.3f) continue;
      bool is_max = true;
      int around = 0, lower = 0, near = 0, near_lower = 0;
      for (int dy = -ring; dy <= ring && is_max; ++dy)
        for (int dx = -ring; dx <= ring; ++dx) {
          const int nx = cx + dx, ny = cy + dy;
          if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const float u = height_map_[ny * w + nx];
          if (u == ninf) continue;
          const int d2 = dx * dx + dy * dy;
          if (d2 <= win * win) {
            // Ties go to the first cell in scan order, so a flat top yields one candidate.
            if (u > v || (u == v && (dy < 0 || (dy == 0 && dx < 0)))) {
              is_max = false;
              break;
            }
            ++near;
            near_lower += u <= v - dp.head_drop;
          } else if (d2 <= ring * ring) {
            ++around;
            lower += u <= v - dp.head_drop;
          }
        }
      const bool shoulders = lower >= kMinShoulderCells && lower * 2 >= around;
      const bool side_view = near >= kSideViewCells && lower + near_lower >= kSideViewCells &&
                             (lower + near_lower) * 2 >= around + near;
      if (!is_max || !(shoulders || side_view)) continue;
      const float imbalance = shoulder_imbalance(cx, cy, w, h, ring, v - float(dp.head_drop));
      if (imbalance <= kMaxShoulderImbalance) heads_.emplace_back(xy.x(), xy.y(), v, imbalance);
    }
  add_cut_heads(ground, cluster);
  // Real heads first, then the highest.
  std::sort(heads_.begin(), heads_.end(),
            [](const auto& a, const auto& b) {
              const bool ca = a.w() >= kCutHead, cb = b.w() >= kCutHead;
              return ca != cb ? cb : a.z() > b.z();
            });
  size_t kept = 0;
  const float dmin2 = float(dp.head_min_distance * dp.head_min_distance);
  for (size_t k = 0; k < heads_.size(); ++k) {
    bool far = true;
    for (size_t j = 0; j < kept && far; ++j)
      far = (heads_[j].head<2>() - heads_[k].head<2>()).squaredNorm() >= dmin2;
    if (far) heads_[kept++] = heads_[k];
  }
  heads_.resize(kept);
  // Two heads closer than two people's shoulders allow are one person's head and a hand raised
  // beside it (waving, scratching the head): the one with shoulders around it is the head.
  const float spacing2 = kHeadSpacing * kHeadSpacing;
  kept = 0;
  for (size_t k = 0; k < heads_.size(); ++k) {
    bool head = true;
    for (size_t j = 0; j < heads_.size() && head; ++j)
      head = j == k || heads_[j].w() >= kCutHead || heads_[k].w() >= kCutHead ||
             (heads_[j].head<2>() - heads_[k].head<2>()).squaredNorm() >= spacing2 ||
             heads_[k].w() < heads_[j].w() || (heads_[k].w() == heads_[j].w() && k < j);
    if (head) heads_[kept++] = heads_[k];
  }
  heads_.resize(kept);

  // One segment per head plus one for the voxels out of every head's reach (a fragment).
  const size_t first = used_segments_;
  const size_t count = heads_.size() + 1;
  if (segments_.size() < first + count) segments_.resize(first + count);
  for (size_t k = 0; k < count; ++k) {
    segments_[first + k].members.clear();
    reserve_largest(segments_[first + k].members, cluster.size(), largest_cluster_);  // none holds more
  }
  used_segments_ += count;
  const float reach2 = float(dp.person_radius * dp.person_radius);
  for (uint32_t i : cluster) {
    const Eigen::Vector2f p(ground.x[i], ground.y[i]);
    size_t best = heads_.size();
    float best_d2 = reach2;
    for (size_t k = 0; k < heads_.size(); ++k) {
      const float d2 = (heads_[k].head<2>() - p).squaredNorm();
      if (d2 <= best_d2 && within_low_reach(d2, ground.z[i], heads_[k].z())) best_d2 = d2, best = k;
    }
    segments_[first + best].members.push_back(i);
  }
  for (size_t k = 0; k < count; ++k) {
    Segment& s = segments_[first + k];
    s.cut = k < heads_.size() && heads_[k].w() >= kCutHead;
    s.cut_bottom = false;
    if (s.cut)
      for (uint32_t i : s.members) s.cut_bottom |= (edge_[i] & kBottom) != 0;
    if (!s.members.empty()) measure(ground, s, hints);
    // Without a head there is no person, however tall and wide the rest is: unless the whole
    // cluster lies on the floor like a person (take_lying() decides, next to a track). Not the
    // headless rest of a cluster with heads: tried on the selection falls, one fall fewer.
    s.lying = false;
    if (k == heads_.size() || s.members.empty()) {
      s.person = false;
      s.lying = heads_.empty() && !s.members.empty() && lies_like_a_person(s);
    }
  }
}

bool PeopleDetector::lies_like_a_person(const Segment& s) const {
  const Eigen::Vector3f ext = s.box.sizes();
  const float length = std::max(ext.x(), ext.y()), width = std::min(ext.x(), ext.y());
  return s.members.size() >= size_t(params_.detector.min_points) && s.top <= kLyingMaxTop &&
         length >= kLyingMinLength && length <= kLyingMaxLength && width <= kLyingMaxWidth;
}

// A lying candidate becomes a person when a confirmed track is within kLyingReach of it and no
// upright person of this frame is within track_radius of that track.
void PeopleDetector::take_lying(std::span<const Eigen::Vector2f> hints) {
  const float taken2 = float(params_.detector.track_radius * params_.detector.track_radius);
  for (size_t c = 0; c < used_segments_; ++c) {
    Segment& sc = segments_[c];
    if (!sc.lying) continue;
    const Eigen::AlignedBox3f& b = sc.box;
    for (const Eigen::Vector2f& h : hints) {
      const Eigen::Vector3f at(h.x(), h.y(), 0.0f);
      if (floor_gap(b, Eigen::AlignedBox3f(at, at)) > kLyingReach) continue;
      bool upright = false;
      for (size_t p = 0; p < used_segments_ && !upright; ++p)
        upright = segments_[p].person && !segments_[p].lying && (segments_[p].head - h).squaredNorm() <= taken2;
      if (!upright) {
        sc.person = true;
        break;
      }
    }
    if (!sc.person) sc.lying = false;
  }
}

const std::vector<Detection>& PeopleDetector::detect(const PointCloud& cloud, const VoxelGrid& voxels,
                                                     const PointCloud& ground, const Clusters& clusters,
                                                     const Eigen::Isometry3f& to_ground, int source_stride,
                                                     std::span<const Eigen::Vector2f> track_hints) {
  const DetectorParams& dp = params_.detector;
  // Which cluster voxels are seen in the top or bottom rows of the image (cut by the view).
  reserve_headroom(edge_, ground.size());
  edge_.assign(ground.size(), 0);
  const int margin = std::max(2, 2 * source_stride);
  const uint32_t width = uint32_t(std::max(1, cloud.width));
  const int rows = cloud.organised() ? cloud.height : 0;
  if (rows > 2 * margin)
    for (size_t c = 0; c < clusters.size(); ++c)
      for (uint32_t v : clusters[c])
        for (uint32_t src : voxels.sources(v)) {
          const int row = int(src / width);
          edge_[v] |= (row < margin ? kTop : 0) | (row + source_stride > rows - margin ? kBottom : 0);
        }
  used_segments_ = 0;
  for (size_t c = 0; c < clusters.size(); ++c) split_by_heads(ground, clusters[c], track_hints);
  candidates_ = int(used_segments_);

  // One person split in two by an occluder (a pole, a chair back) has two "heads" closer than
  // head_min_distance once the parts are seen together: merge such persons.
  const float dmin = float(dp.head_min_distance);
  for (size_t a = 0; a < used_segments_; ++a) {
    Segment& sa = segments_[a];
    if (!sa.person) continue;
    for (size_t b = a + 1; b < used_segments_; ++b) {
      Segment& sb = segments_[b];
      if (!sb.person || (sa.head - sb.head).norm() >= dmin) continue;
      reserve_headroom(sa.members, sa.members.size() + sb.members.size());
      sa.members.insert(sa.members.end(), sb.members.begin(), sb.members.end());
      sb.members.clear(), sb.person = false;
      measure(ground, sa, track_hints);
      sa.person = true;
    }
  }
  take_lying(track_hints);
  // Fragments (an arm beyond a gap, legs below an occluder, the voxels out of a head's reach)
  // join the nearest person within merge_distance; the others are dropped.
  for (size_t f = 0; f < used_segments_; ++f) {
    Segment& sf = segments_[f];
    if (sf.person || sf.members.empty()) continue;
    size_t best = used_segments_;
    float best_gap = float(dp.merge_distance);
    for (size_t p = 0; p < used_segments_; ++p) {
      if (!segments_[p].person) continue;
      const float gap = floor_gap(sf.box, segments_[p].box);
      if (gap <= best_gap) best_gap = gap, best = p;
    }
    if (best == used_segments_) continue;
    Segment& sp = segments_[best];
    // A fragment may not make the person implausibly wide.
    Eigen::AlignedBox3f merged = sp.box;
    merged.extend(sf.box);
    if (std::max(merged.sizes().x(), merged.sizes().y()) > dp.max_width) continue;
    // Only what the person's body can reach joins (legs, a hand): not the far end of a table.
    reserve_headroom(sp.members, sp.members.size() + sf.members.size());
    const size_t before = sp.members.size();
    size_t kept = 0;
    for (uint32_t i : sf.members) {
      const float d2 = (Eigen::Vector2f(ground.x[i], ground.y[i]) - sp.head).squaredNorm();
      if (within_low_reach(d2, ground.z[i], sp.top)) sp.members.push_back(i);
      else sf.members[kept++] = i;
    }
    sf.members.resize(kept);
    if (sp.members.size() == before) continue;
    const Eigen::Vector2f head = sp.head;
    const float top = sp.top;
    measure(ground, sp, track_hints);
    sp.person = true;
    sp.top = top, sp.head = head;  // a fragment has no head: a raised hand is not the height
  }

  // Detections beyond this frame's count wait in spare_ with their buffers (pixels, cloud), so a
  // person who comes back (or a frame with one detection more) allocates nothing.
  size_t n = 0;
  for (size_t s = 0; s < used_segments_; ++s) {
    if (!segments_[s].person) continue;
    if (detections_.size() <= n) {
      if (spare_.empty()) spare_.emplace_back();
      detections_.push_back(std::move(spare_.back()));
      spare_.pop_back();
    }
    fill_detection(cloud, voxels, ground, segments_[s], to_ground, source_stride, detections_[n++]);
  }
  while (detections_.size() > n) {
    spare_.push_back(std::move(detections_.back()));
    detections_.pop_back();
  }
  return detections_;
}

void PeopleDetector::fill_detection(const PointCloud& cloud, const VoxelGrid& voxels,
                                    const PointCloud& ground, const Segment& s,
                                    const Eigen::Isometry3f& to_ground, int stride, Detection& d) {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  d.histogram.clear();
  for (uint32_t i : s.members) {
    sum += ground.point(i);
    d.histogram.add(ground.r[i], ground.g[i], ground.b[i]);
  }
  d.histogram.normalise();
  d.centroid = sum / float(s.members.size());
  d.box = s.box;
  d.height = s.top;
  d.head = s.head;
  d.confidence = s.coverage;
  d.truncated = s.cut;
  d.voxels = int(s.members.size());

  // Full-resolution pixels: each source of a voxel stands for its stride x stride block; a
  // block pixel belongs to the person when its depth is within a leaf of the source's.
  d.pixels.clear();
  size_t sources = 0;
  for (uint32_t v : s.members) sources += voxels.sources(v).size();
  reserve_largest(d.pixels, sources * size_t(stride * stride), largest_pixels_);  // at most this many
  const float tol = float(params_.voxel.detection_leaf);
  const int width = cloud.width, height = cloud.height;
  int c0 = width, r0 = height, c1 = -1, r1 = -1;
  for (uint32_t v : s.members)
    for (uint32_t src : voxels.sources(v)) {
      const int row = int(src / uint32_t(width)), col = int(src % uint32_t(width));
      const float zs = cloud.z[src];
      for (int r = row; r < std::min(height, row + stride); ++r)
        for (int c = col; c < std::min(width, col + stride); ++c) {
          const size_t j = size_t(r) * width + c;
          if (std::isfinite(cloud.z[j]) && std::abs(cloud.z[j] - zs) <= tol) d.pixels.push_back(uint32_t(j));
        }
      c0 = std::min(c0, col), r0 = std::min(r0, row);
      c1 = std::max(c1, std::min(width - 1, col + stride - 1)),
      r1 = std::max(r1, std::min(height - 1, row + stride - 1));
    }
  d.image_box[0] = c0, d.image_box[1] = r0, d.image_box[2] = c1, d.image_box[3] = r1;

  // The person's points in the ground frame, then the flow resolution grid.
  reserve_headroom(person_points_.x, d.pixels.size());
  person_points_.reserve(person_points_.x.capacity());
  person_points_.resize(d.pixels.size());
  person_points_.width = int(d.pixels.size()), person_points_.height = 1;
  const Eigen::Matrix3f R = to_ground.linear();
  const Eigen::Vector3f t = to_ground.translation();
  for (size_t k = 0; k < d.pixels.size(); ++k) {
    const uint32_t j = d.pixels[k];
    const Eigen::Vector3f p = R * Eigen::Vector3f(cloud.x[j], cloud.y[j], cloud.z[j]) + t;
    person_points_.set(k, p.x(), p.y(), p.z(), cloud.r[j], cloud.g[j], cloud.b[j]);
  }
  copy_largest(flow_filter_.filter(person_points_).cloud, d.cloud, largest_cloud_);
}

}  // namespace actiond::perception
