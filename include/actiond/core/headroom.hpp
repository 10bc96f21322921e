#pragma once
// Buffer growth with headroom (issue #9: no allocation per frame in steady state). A person's
// cloud changes size from frame to frame; vector::assign / resize / copy-assignment grow a buffer
// to exactly the new size, so every new largest cloud would reallocate it (and a person walking
// towards the camera makes one nearly every frame). Reserving half as much again makes the
// growth geometric: a buffer reallocates a few times while it warms up, then never.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace actiond {

template <class T, class A>
inline void reserve_headroom(std::vector<T, A>& v, size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 2);
}

// Buffers of pooled items (detections, tracks) serve whichever person comes in their place next:
// one that must grow grows to 1.5 x the largest size any of them has needed (`largest`, shared by
// the pool), so after warm-up none allocates. V: a std::vector or a PointCloud.
template <class V>
inline void reserve_largest(V& v, size_t n, size_t& largest) {
  largest = std::max(largest, n);
  if (v.capacity() < n) v.reserve(largest + largest / 2);
}
// `to` = `from`, through reserve_largest (assignment keeps the capacity).
template <class V>
inline void copy_largest(const V& from, V& to, size_t& largest) {
  reserve_largest(to, from.size(), largest);
  to = from;
}

// Warm capacity. Growth on demand still allocates at every new high-water mark: a new largest
// person cloud, a new largest number of people, a track id never seen. Those keep coming for
// minutes (people come closer, tracks split and merge), so the per-person pools (the tracker's
// tracks, the flow and recogniser states, the detector's detections) are filled when they are
// built, for kWarmPeople people with room for kWarmPoints points each (person clouds at the
// 2 cm flow leaf have 1,500-5,000 points; two people merged for a moment, up to twice that). A
// scene within these bounds then allocates nothing once its first frames have run; beyond them
// the buffers grow as above. The cost is memory reserved up front: about 2 MB a person.
inline constexpr size_t kWarmPeople = 8;
inline constexpr size_t kWarmPoints = 8192;

}  // namespace actiond
