#include "shellspace/path_io.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "shellspace/mesh_io.h"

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
  if (error) throw FileError(folder, "cannot create output folder (" + error.message() + ")");
  std::vector<std::string> written;
  const int n = static_cast<int>(shapes.size());
  for (int k = 0; k < n; ++k) {
    written.push_back((std::filesystem::path(folder) / PathShapeName(prefix, k, n, extension)).string());
    WriteMesh(written.back(), shapes[k], faces);
  }
  return written;
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw FileError(path, "cannot write file");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw FileError(path, "cannot write file");
  }
}

}  // namespace shellspace
