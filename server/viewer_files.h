#pragma once
/// @file
/// The browser viewer's files (server/viewer/), embedded into grasp-server at build time
/// (cmake/embed_files.cmake), so that the page is served wherever the binary is: installed, in
/// the image, or in a build tree.

#include <string_view>
#include <vector>

namespace grasp::server {

struct EmbeddedFile {
  /// The file's name in server/viewer/, e.g. "index.html".
  std::string_view name;
  /// Its Content-Type, from its extension.
  std::string_view content_type;
  std::string_view content;
};

/// Every file of server/viewer/, by name.
const std::vector<EmbeddedFile>& ViewerFiles();

}  // namespace grasp::server
