#pragma once
// The pipeline's view of a frame as the service's plain picture struct: the frame's depth and
// colour and each confirmed person's box in the image (the bounding box of their detection's
// pixels). Used for the web view's live depth view and for event snapshots.
#include "actiond/app/pipeline.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/service/frame_picture.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace actiond::app {

// Fills `out`, reusing its buffers (and `scratch`'s): nothing is allocated once they have grown
// to the frame's size and the number of people, so the pipeline thread may call it per frame.
void fill_frame_picture(const Frame& frame, const Pipeline& pipeline, double unix_time, service::FramePicture& out,
                        std::vector<uint32_t>& scratch);

// An event's snapshot: that person's box only, each panel at most 160 pixels wide; without the
// colour panel when the PNG would pass kMaxSnapshotBytes, and "" when even that does.
inline constexpr size_t kMaxSnapshotBytes = 96 * 1024;
std::string event_snapshot_png(const service::FramePicture& picture, uint64_t track);

}  // namespace actiond::app
