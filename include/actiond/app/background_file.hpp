#pragma once
// The learned empty room kept across restarts (perception::BackgroundModel): a small binary file
// in the state directory, written now and then and at shutdown, read at start. Layout (little
// endian): "ACTDBG1\0", u32 cols, u32 rows, u32 stride, u32 key length, the key (the input it was
// learned from), cols * rows f32 depths (metres, 0 = unknown), u32 CRC-32 of everything before.
#include "actiond/perception/background_model.hpp"
#include "actiond/perception/params.hpp"

#include <string>

namespace actiond::app {

// The file a BackgroundParams resolves to: its path; "" = $STATE_DIRECTORY/background.bin when
// the service manager set a state directory, else none (""); "none" = none.
std::string resolve_background_path(const perception::BackgroundParams& p);

// Writes atomically (a temporary file renamed over the old one). Returns "" or what went wrong.
std::string save_background(const std::string& path, const perception::BackgroundModel& model,
                            const std::string& key);

// Restores `model` from `path`. Returns "" when it was restored; else why not (no file, a corrupt
// file, another size or input): the model is then untouched and starts fresh.
std::string load_background(const std::string& path, perception::BackgroundModel& model, const std::string& key);

}  // namespace actiond::app
