#pragma once
// The files the daemon serves from its own binary: the web view at / (web/*.html, .js, .css) and
// the OpenAPI document at /api/v1/openapi.json (docs/openapi.json). CMake compiles them in
// (cmake/embed_files.cmake); nothing is read from disk or fetched at run time.
#include <string_view>
#include <vector>

namespace actiond::service {

struct WebAsset {
  std::string_view path;          // URL path, e.g. "/", "/app.js", "/api/v1/openapi.json"
  std::string_view content_type;  // e.g. "text/html; charset=utf-8"
  std::string_view data;
};

const std::vector<WebAsset>& web_assets();
// The asset served at `path`, or null.
const WebAsset* find_web_asset(std::string_view path);

}  // namespace actiond::service
