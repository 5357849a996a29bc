#pragma once
// The page's files, built into the binary (view/web, embedded by view/cmake/embed_assets.cmake).

#include <span>
#include <string_view>

namespace cbtrl::view {

struct WebAsset {
  std::string_view path;  ///< "/index.html", "/view.js", ...
  std::string_view type;  ///< Content-Type
  std::string_view body;
};

std::span<const WebAsset> webAssets();

}  // namespace cbtrl::view
