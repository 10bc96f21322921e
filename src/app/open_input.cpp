#include "actiond/app/open_input.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/reconnecting_source.hpp"
#include "actiond/sim/synth_source.hpp"

namespace actiond::app {

std::unique_ptr<io::FrameSource> open_input(const std::string& uri, const io::SourceOptions& options) {
  io::SourceUri parsed = io::parse_source_uri(uri);
  if (parsed.scheme == "synth") return std::make_unique<sim::SynthSource>(parsed.options, options);
  if (parsed.scheme != "openni") return io::open_source(parsed, options);
  // A live camera: reopened with backoff when it is unplugged or stalls (the daemon never ends).
  io::ReconnectParams rp;
  rp.stall_timeout_s = options.stall_timeout_s;
  return std::make_unique<io::ReconnectingSource>(
      uri, [parsed, options] { return io::open_source(parsed, options); }, rp);
}

}  // namespace actiond::app
