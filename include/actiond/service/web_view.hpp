#pragma once
// The routes of the web view (docs/api.md): the page and the OpenAPI document compiled into the
// binary (served without a token: the page asks for one), the newest frame as a PNG, the action
// model, and the pictures kept with events. Loop thread only; http_api.cpp routes to them.
#include "actiond/service/event_store.hpp"
#include "actiond/service/http_api.hpp"
#include "actiond/service/latest_frame.hpp"
#include "actiond/service/model_info.hpp"
#include "actiond/service/web_assets.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace actiond::service {

// The WebSocket subprotocol the stream speaks; a browser authenticates by offering
// "bearer.TOKEN" beside it (it cannot set an Authorization header on a WebSocket).
inline constexpr const char* kStreamProtocol = "actiond.v1";

HttpResponse asset_response(const WebAsset& asset);
// 200 image/png with X-Actiond-Frame, or 503 no_frame before the first frame.
HttpResponse get_frame_png(LatestFrame& frame, double now_monotonic_s);
HttpResponse get_model(const ModelInfo& model);
// "/api/v1/events/ID/snapshot.png" -> ID; nullopt for any other path.
std::optional<uint64_t> snapshot_route(const std::string& path);
// 200 image/png, or 404 when the event does not exist or has no picture.
HttpResponse get_event_snapshot(const EventStore& store, uint64_t id);
// The token offered as "bearer.TOKEN" in a Sec-WebSocket-Protocol list ("" when none).
std::string subprotocol_token(const std::string& header);
// Whether the list offers kStreamProtocol (the answer must then name it).
bool offers_stream_protocol(const std::string& header);

}  // namespace actiond::service
