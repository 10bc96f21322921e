#pragma once
// Opens the input named by a URI: every io scheme, plus `synth:` (the sim module's live
// synthetic camera), which only the app may know. Live cameras come wrapped in the
// reconnecting source, so an unplugged camera is reopened with backoff.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/source_uri.hpp"

#include <memory>
#include <string>

namespace actiond::app {

// Throws InputError naming the URI and what was wrong.
std::unique_ptr<io::FrameSource> open_input(const std::string& uri, const io::SourceOptions& options);

}  // namespace actiond::app
