// The dispatch from a parsed URI to the source that reads it (every io scheme; `synth:` is the
// app's, since io may not know the sim module).
#include "actiond/core/error.hpp"
#include "actiond/io/image_sequence_source.hpp"
#include "actiond/io/openni_source.hpp"
#include "actiond/io/pcd_source.hpp"
#include "actiond/io/rgbd_source.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/io/tum_source.hpp"

namespace actiond::io {

std::unique_ptr<FrameSource> open_source(const SourceUri& uri, const SourceOptions& options) {
  if (uri.scheme == "rgbd") return std::make_unique<RgbdSource>(uri.target, options);
  if (uri.scheme == "pcd") return std::make_unique<PcdSource>(uri.target, options, PcdSourceParams::from_uri(uri.options));
  if (uri.scheme == "tum") return std::make_unique<TumSource>(uri.target, options, TumParams::from_uri(uri.options));
  if (uri.scheme == "seq") return std::make_unique<ImageSequenceSource>(uri.target, options, ImageSequenceParams::from_uri(uri.options));
  if (uri.scheme == "openni" || uri.scheme == "oni") return std::make_unique<OpenNiSource>(uri, options);
  throw InputError("source scheme '" + uri.scheme + "' is not supported by this build");
}

}  // namespace actiond::io
