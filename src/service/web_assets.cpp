#include "actiond/service/web_assets.hpp"

namespace actiond::service {

const WebAsset* find_web_asset(std::string_view path) {
  for (const WebAsset& a : web_assets())
    if (a.path == path) return &a;
  return nullptr;
}

}  // namespace actiond::service
