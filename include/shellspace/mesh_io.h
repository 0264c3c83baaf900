// shellspace/mesh_io.h
//
// Reading and writing triangle meshes as OBJ and PLY (ASCII and binary). Reading
// returns the raw vertex positions and triangles after checking the file; it does
// not check the topology (see shellspace/shape.h for a mesh that is ready to use).
//
// Precision: ASCII output writes 17 significant digits and binary PLY writes IEEE
// doubles, so every written coordinate reads back bit for bit.
//
// Errors: shellspace::Error with a one-line message that starts with the file path,
// e.g. "data/x.ply: truncated or malformed PLY data". Writing goes to a temporary
// file in the target folder that is renamed into place, so a failed write never
// leaves a half-written file under the target name.
#ifndef SHELLSPACE_MESH_IO_H_
#define SHELLSPACE_MESH_IO_H_

#include <string>
#include <vector>

#include "shellspace/types.h"

namespace shellspace {

enum class MeshFormat {
  kFromExtension,  // .obj -> kObj, .ply -> kPlyBinary (reading: whatever the file is)
  kObj,
  kPlyAscii,
  kPlyBinary,
};

struct MeshData : TriangleMesh {
  // Things done to the input that a user should hear of, e.g.
  // "triangulated 12 quadrilaterals into 24 triangles".
  std::vector<std::string> notes;
};

struct ReadMeshOptions {
  // Reject a vertex that no face uses ("vertex V is not used by any face", as
  // Topology::FromFaces says), found before the mesh is stored.
  bool require_all_vertices_used = false;
};

// Reads an OBJ or PLY file (by extension, case-insensitive). Rejects what
// shellspace/input_files.h refuses (anything but a regular file within the size
// limit), empty, truncated or malformed files, unknown extensions, faces with fewer
// than three vertices, out-of-range indices and non-finite coordinates. Polygons with
// more than three vertices are fan-triangulated and reported in `notes`.
//
// Cost: two streaming passes over the file through a 1 MiB buffer; the first checks
// everything and counts, the second stores (an OBJ face that refers to a vertex
// further down the file adds a checking pass in between). Peak memory is the returned
// mesh (24 bytes per vertex, 12 per triangle) plus one bit per vertex and the buffer,
// whatever the file's size, and a file that fails a check fails before the mesh is
// allocated. Running out of memory is an Error naming the file, not std::bad_alloc.
MeshData ReadMesh(const std::string& path);
MeshData ReadMesh(const std::string& path, const ReadMeshOptions& options);

// Writes positions and faces. Throws shellspace::Error on failure (folder missing,
// not writable, non-finite coordinates, indices out of range).
void WriteMesh(const std::string& path, const Positions& vertices, const Faces& faces,
               MeshFormat format = MeshFormat::kFromExtension);

// The file extension of `path` in lower case without the dot ("obj", "ply"), or "".
std::string MeshExtension(const std::string& path);

}  // namespace shellspace

#endif  // SHELLSPACE_MESH_IO_H_
