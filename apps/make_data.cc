// Writes the procedural meshes that shellspace ships under data/ (and that tests and
// demos use): flat plate and hexagon, cylinder and sphere, a face-like relief, and
// deformed versions with the same connectivity, a collection of plates under
// data/collection/ and the key frames of a spline under data/spline/. Deterministic: running it again reproduces the files.
//
//   shellspace_make_data [--out DIR]     (default: data)
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "shellspace/mesh_io.h"
#include "shellspace/procedural.h"

namespace {

// The variation of the plate that the transport, combine and holonomy examples carry:
// z += height sin(pi x) sin(pi y) on the unit square (zero on the boundary).
shellspace::Positions SineBump(const shellspace::Positions& plate, double height) {
  shellspace::Positions bumped = plate;
  for (int v = 0; v < plate.rows(); ++v)
    bumped(v, 2) += height * std::sin(M_PI * plate(v, 0)) * std::sin(M_PI * plate(v, 1));
  return bumped;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace shellspace;
  CLI::App app{"Write the procedural meshes shipped under data/"};
  std::string out = "data";
  app.add_option("--out", out, "output folder (must exist)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    auto write = [&](const std::string& name, const Positions& v, const Faces& f) {
      WriteMesh(out + "/" + name, v, f);
      std::cout << out << "/" << name << ": " << v.rows() << " vertices, " << f.rows() << " faces\n";
    };
    const TriangleMesh plate = MakePlate(20, 20);
    write("plate.obj", plate.vertices, plate.faces);
    write("plate_rolled.obj", RollPlate(plate.vertices, 1.5 * M_PI), plate.faces);
    write("plate_bent.obj", BendPlate(plate.vertices, M_PI / 2, M_PI / 6), plate.faces);
    write("plate_bump.obj", SineBump(plate.vertices, 0.05), plate.faces);
    const TriangleMesh hexagon = MakeHexagon(10);
    write("hexagon.obj", hexagon.vertices, hexagon.faces);
    write("hexagon_bump.obj", AddBump(hexagon.vertices, 0.3, 0.4), hexagon.faces);
    const TriangleMesh cylinder = MakeCylinder(32, 16);
    write("cylinder.obj", cylinder.vertices, cylinder.faces);
    write("cylinder_twisted.obj", TwistCylinder(cylinder.vertices, M_PI / 2), cylinder.faces);
    const TriangleMesh sphere = MakeSphere(3);
    write("sphere.obj", sphere.vertices, sphere.faces);
    // At the scale of the third-party face meshes (edges of about 3 units), so that the
    // same material is a membrane-dominated shell with the same stiffness ratio
    // eta / edge^2 as there.
    const TriangleMesh face = MakeFace(12, 40.0);
    write("face.obj", face.vertices, face.faces);
    write("face_smile.obj", Smile(face.vertices), face.faces);
    write("face_disgust.obj", Disgust(face.vertices), face.faces);
    // A collection for the collection commands (mean, distances, pga): a plate bent and
    // twisted by several amounts in several directions, listed in shapes.txt (--list).
    const std::string folder = out + "/collection";
    std::filesystem::create_directories(folder);
    const TriangleMesh small = MakePlate(16, 16);
    const Positions& flat = small.vertices;
    const std::vector<std::pair<std::string, Positions>> collection = {
        {"flat.obj", flat},
        {"bent_x.obj", BendPlate(flat, 0.8)},
        {"bent_x_more.obj", BendPlate(flat, 1.6)},
        {"bent_x_down.obj", BendPlate(flat, -1.0)},
        {"bent_y.obj", BendPlate(flat, 0.0, 1.2)},
        {"bent_xy.obj", BendPlate(flat, 0.9, 0.6)},
        {"twisted.obj", TwistPlate(flat, 0.6)},
        {"twisted_more.obj", TwistPlate(flat, 1.2)},
        {"twisted_back.obj", TwistPlate(flat, -0.9)},
        {"bent_twisted.obj", TwistPlate(BendPlate(flat, 0.8), 0.6)},
    };
    std::string list =
        "# The plate collection written by shellspace_make_data (data/README.md): one mesh per line,\n"
        "# relative to this file, for --list of the collection commands.\n";
    for (const auto& [name, shape] : collection) {
      write("collection/" + name, shape, small.faces);
      list += name + "\n";
    }
    std::ofstream file(folder + "/shapes.txt");
    file << list;
    if (!file) throw Error(folder + "/shapes.txt: cannot write");
    std::cout << folder << "/shapes.txt: " << collection.size() << " shapes\n";
    // Key frames for the spline example (docs/splines.md): a small plate bending one
    // way, then the other, then twisting.
    std::filesystem::create_directories(out + "/spline");
    const TriangleMesh key = MakePlate(10, 10);
    write("spline/key_0_flat.obj", key.vertices, key.faces);
    write("spline/key_1_bent_up.obj", BendPlate(key.vertices, 1.0), key.faces);
    write("spline/key_2_bent_down.obj", BendPlate(key.vertices, -0.8, 0.3), key.faces);
    write("spline/key_3_twisted.obj", TwistPlate(key.vertices, 1.0), key.faces);
    // Stand-ins for the paper's meshes in its figure gallery (docs/paper.md): a strip
    // wound into a helix and the helix slightly twisted about its axis (Fig. 2), the
    // hexagon bent and twisted (the corners of the geodesic triangle of Fig. 11).
    std::filesystem::create_directories(out + "/paper");
    const TriangleMesh strip = MakePlate(48, 4, 4.0, 0.4);
    const Positions helix = WindHelix(strip.vertices, 1.5, 0.5, 0.6);
    write("paper/helix.obj", helix, strip.faces);
    write("paper/helix_twisted.obj", TwistCylinder(helix, M_PI / 16), strip.faces);
    write("paper/hexagon_bent.obj", BendPlate(hexagon.vertices, M_PI / 2), hexagon.faces);
    write("paper/hexagon_twisted.obj", TwistPlate(hexagon.vertices, M_PI / 2), hexagon.faces);
  } catch (const Error& e) {
    std::cerr << "shellspace_make_data: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
