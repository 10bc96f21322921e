#pragma once
// The bearer token of the REST API and the WebSocket stream, read from service.token_file.
#include <string>

namespace actiond::service {

// Reads a bearer token file: trims whitespace; throws InputError when it cannot be read, is
// empty, is not a regular file, or when its mode lets others (world) read or write it.
std::string read_token_file(const std::string& path);

}  // namespace actiond::service
