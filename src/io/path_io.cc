#include "shellspace/path_io.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "shellspace/mesh_io.h"
#include "io/file_io.h"

namespace shellspace {

std::string PathShapeName(const std::string& prefix, int k, int n, const std::string& extension) {
  const int digits = std::max(2, static_cast<int>(std::to_string(std::max(n - 1, 0)).size()));
  char number[32];
  std::snprintf(number, sizeof(number), "%0*d", digits, k);
  return prefix + "_" + number + "." + extension;
}

std::vector<std::string> WritePathShapes(const std::string& folder, const std::vector<Positions>& shapes,
                                         const Faces& faces, const std::string& extension,
                                         const std::string& prefix) {
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) throw internal::FileError(folder, "cannot create output folder (" + error.message() + ")");
  std::vector<std::string> written;
  const int n = static_cast<int>(shapes.size());
  for (int k = 0; k < n; ++k) {
    written.push_back((std::filesystem::path(folder) / PathShapeName(prefix, k, n, extension)).string());
    WriteMesh(written.back(), shapes[k], faces);
  }
  return written;
}

}  // namespace shellspace
