#pragma once
// Camera intrinsics stored beside recorded data, in the two forms our data sets use:
//   Open3D's PinholeCameraIntrinsic JSON: {"width", "height", "intrinsic_matrix": 3x3 column-major}
//     (also accepted: {"width", "height", "fx", "fy", "cx", "cy"})
//   OpenCV FileStorage XML: <KEY type_id="opencv-matrix"><rows>3</rows><cols>3</cols>
//     <data>fx 0 cx 0 fy cy 0 0 1</data></KEY> (row-major), without the image size.
#include "actiond/core/camera_intrinsics.hpp"

#include <string>

namespace actiond::io {

// Throws InputError naming the file and the key that is missing or malformed.
CameraIntrinsics read_intrinsics_json(const std::string& path);
// `width` and `height` come from the images (the XML does not hold them).
CameraIntrinsics read_opencv_intrinsics_xml(const std::string& path, const std::string& key, int width,
                                            int height);

}  // namespace actiond::io
