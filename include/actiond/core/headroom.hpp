#pragma once
// Buffer growth with headroom (issue #9: no allocation per frame in steady state). A person's
// cloud changes size from frame to frame; vector::assign / resize / copy-assignment grow a buffer
// to exactly the new size, so every new largest cloud would reallocate it (and a person walking
// towards the camera makes one nearly every frame). Reserving half as much again makes the
// growth geometric: a buffer reallocates a few times while it warms up, then never.
#include <cstddef>
#include <vector>

namespace actiond {

template <class T, class A>
inline void reserve_headroom(std::vector<T, A>& v, size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 2);
}

}  // namespace actiond
