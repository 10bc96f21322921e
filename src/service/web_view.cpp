#include "actiond/service/web_view.hpp"

#include <nlohmann/json.hpp>

#include <cctype>

namespace actiond::service {
namespace {

// The items of a comma-separated header value, trimmed.
std::vector<std::string> header_items(const std::string& header) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= header.size()) {
    size_t end = header.find(',', start);
    if (end == std::string::npos) end = header.size();
    size_t a = start, b = end;
    while (a < b && std::isspace(static_cast<unsigned char>(header[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(header[b - 1]))) --b;
    if (b > a) out.push_back(header.substr(a, b - a));
    start = end + 1;
  }
  return out;
}

HttpResponse png_response(std::string bytes) {
  HttpResponse r;
  r.content_type = "image/png";
  r.body = std::move(bytes);
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

}  // namespace

HttpResponse asset_response(const WebAsset& asset) {
  HttpResponse r;
  r.content_type = std::string(asset.content_type);
  r.body = std::string(asset.data);
  // The page changes with the binary: revalidate, never serve a stale copy after an upgrade.
  r.headers.emplace_back("Cache-Control", "no-cache");
  return r;
}

HttpResponse get_frame_png(LatestFrame& frame, double now) {
  const LatestFrame::Png png = frame.png(now);
  if (!png.bytes) return api_error(503, "no_frame", "no frame yet: the camera has not delivered one");
  HttpResponse r = png_response(*png.bytes);
  r.headers.emplace_back("X-Actiond-Frame", std::to_string(png.frame));
  return r;
}

HttpResponse get_model(const ModelInfo& model) {
  HttpResponse r;
  r.body = nlohmann::json({{"model", model.path}, {"classes", model.classes}}).dump();
  return r;
}

std::optional<uint64_t> snapshot_route(const std::string& path) {
  static const std::string prefix = "/api/v1/events/", suffix = "/snapshot.png";
  if (path.size() <= prefix.size() + suffix.size() || !path.starts_with(prefix) || !path.ends_with(suffix))
    return std::nullopt;
  const std::string digits = path.substr(prefix.size(), path.size() - prefix.size() - suffix.size());
  if (digits.empty() || digits.size() > 19) return std::nullopt;
  uint64_t id = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    id = id * 10 + uint64_t(c - '0');
  }
  return id;
}

HttpResponse get_event_snapshot(const EventStore& store, uint64_t id) {
  std::optional<std::string> png = store.snapshot(id);
  if (!png) {
    if (!store.get(id)) return api_error(404, "not_found", "no event " + std::to_string(id) + " in the store");
    return api_error(404, "not_found", "event " + std::to_string(id) + " has no snapshot (only action_started and alert events keep one)");
  }
  return png_response(std::move(*png));
}

std::string subprotocol_token(const std::string& header) {
  for (const std::string& item : header_items(header))
    if (item.size() > 7 && item.compare(0, 7, "bearer.") == 0) return item.substr(7);
  return "";
}

bool offers_stream_protocol(const std::string& header) {
  for (const std::string& item : header_items(header))
    if (item == kStreamProtocol) return true;
  return false;
}

}  // namespace actiond::service
