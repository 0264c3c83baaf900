// Writes the inputs of the robustness table (docs/robustness.md, scripts/robustness.sh)
// that are not shipped: generated interpolation pairs (plates of 21 x 21 and 41 x 41
// vertices rolled and bent, a saddle into the saddle turned by 45 degrees, the cylinder
// twisted by 2 pi) and the second shapes of the extrapolation shots, s_1 = s_0 + h (B - A)
// for shipped pairs (A, B) and a small and a large h. Deterministic.
//
//   robustness_data --out DIR [--data DIR]     (--data: the shipped meshes, default data)
//
// Prints one line per pair: "pair NAME A B" or "shot NAME S0 S1".
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "shellspace/mesh_io.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"

namespace {

using shellspace::Positions;

// z = amplitude (u^2 - v^2) in coordinates (u, v) about the plate's centre, turned by
// `turn` radians: turn = pi / 4 gives amplitude 2 u v, the other saddle of the pair.
Positions Saddle(const Positions& plate, double amplitude, double turn) {
  Positions saddle = plate;
  for (int v = 0; v < plate.rows(); ++v) {
    const double x = plate(v, 0) - 0.5, y = plate(v, 1) - 0.5;
    const double u = std::cos(turn) * x + std::sin(turn) * y, w = -std::sin(turn) * x + std::cos(turn) * y;
    saddle(v, 2) = amplitude * (u * u - w * w);
  }
  return saddle;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace shellspace;
  CLI::App app{"Write the generated inputs of the robustness table"};
  std::string out, data = "data";
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--data", data, "folder of the shipped meshes")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    auto pair = [&](const std::string& name, const Positions& a, const Positions& b, const Faces& faces) {
      WriteMesh(out + "/" + name + "_a.obj", a, faces);
      WriteMesh(out + "/" + name + "_b.obj", b, faces);
      std::cout << "pair " << name << " " << out << "/" << name << "_a.obj " << out << "/" << name << "_b.obj\n";
    };
    for (int n : {20, 40}) {
      const TriangleMesh plate = MakePlate(n, n);
      const std::string size = std::to_string(n + 1);
      pair("plate" + size + "_rolled", plate.vertices, RollPlate(plate.vertices, M_PI), plate.faces);
      pair("plate" + size + "_bent", plate.vertices, BendPlate(plate.vertices, M_PI / 2), plate.faces);
    }
    const TriangleMesh plate = MakePlate(20, 20);
    pair("saddle", Saddle(plate.vertices, 1.0, 0.0), Saddle(plate.vertices, 1.0, M_PI / 4), plate.faces);
    const TriangleMesh cylinder = MakeCylinder(32, 16);
    pair("cylinder_twisted_2pi", cylinder.vertices, TwistCylinder(cylinder.vertices, 2 * M_PI), cylinder.faces);
    // Shots: s_1 = s_0 + h (B - A).
    for (const char* base : {"hexagon", "plate", "face"}) {
      const std::string name = base;
      const std::string target = name == "hexagon" ? "hexagon_bump" : name == "plate" ? "plate_bent" : "face_smile";
      const MeshData a = ReadMesh(data + "/" + name + ".obj");
      const MeshData b = ReadMesh(data + "/" + target + ".obj");
      for (const auto& [label, h] : {std::pair<const char*, double>{"small", 0.02}, {"large", 0.2}}) {
        const std::string file = out + "/" + name + "_step_" + label + ".obj";
        WriteMesh(file, Blend(a.vertices, b.vertices, h), a.faces);
        std::cout << "shot " << name << "->" << target << "_h" << h << " " << data << "/" << name << ".obj " << file
                  << "\n";
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "robustness_data: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
