// shellspace/path_io.h
//
// Writing a sequence of shapes (a path, a shot geodesic) into an output folder as
// PREFIX_00.EXT, PREFIX_01.EXT, ... (zero-padded to sort), every file written
// atomically. The folder is created if missing.
#ifndef SHELLSPACE_PATH_IO_H_
#define SHELLSPACE_PATH_IO_H_

#include <string>
#include <vector>

#include "shellspace/types.h"

namespace shellspace {

// The file name of shape k of n: PREFIX_kk.EXT with at least two digits.
std::string PathShapeName(const std::string& prefix, int k, int n, const std::string& extension);

// Writes the shapes; returns the paths written. `extension` is "obj" or "ply".
std::vector<std::string> WritePathShapes(const std::string& folder, const std::vector<Positions>& shapes,
                                         const Faces& faces, const std::string& extension,
                                         const std::string& prefix = "shape");

}  // namespace shellspace

#endif  // SHELLSPACE_PATH_IO_H_
