#include "shellspace/procedural.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace shellspace {
namespace {

void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

// Adds the two triangles of the quad (a, b, c, d) (counter-clockwise), split along
// a-c or b-d.
void AddQuad(std::vector<std::array<int, 3>>* faces, int a, int b, int c, int d, bool split_ac) {
  if (split_ac) {
    faces->push_back({a, b, c});
    faces->push_back({a, c, d});
  } else {
    faces->push_back({a, b, d});
    faces->push_back({b, c, d});
  }
}

Faces ToFaces(const std::vector<std::array<int, 3>>& faces) {
  Faces out(faces.size(), 3);
  for (size_t f = 0; f < faces.size(); ++f) out.row(f) << faces[f][0], faces[f][1], faces[f][2];
  return out;
}

// The faces of an nx x ny grid of quads, quad (i, j) with corners index(i, j),
// index(i + 1, j), index(i + 1, j + 1), index(i, j + 1), split along alternating
// diagonals (a checkerboard), so that the mesh has no preferred direction.
template <typename Index>
Faces GridFaces(int nx, int ny, const Index& index) {
  std::vector<std::array<int, 3>> faces;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      AddQuad(&faces, index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1), (i + j) % 2 == 0);
  return ToFaces(faces);
}

// Bends coordinate `u` (centred at u_mid, arc length preserved) into an arc of
// `angle` radians in the (u, z) plane: returns the new (u, dz).
std::pair<double, double> Arc(double u, double u_mid, double length, double angle) {
  if (angle == 0.0) return {u, 0.0};
  const double radius = length / angle;
  const double phi = (u - u_mid) / radius;
  return {u_mid + radius * std::sin(phi), radius * (1.0 - std::cos(phi))};
}

// exp(-((u - cu) / su)^2 - ((v - cv) / sv)^2): the bumps of the face and its smile.
double Gaussian(double u, double v, double cu, double cv, double su, double sv) {
  const double du = (u - cu) / su, dv = (v - cv) / sv;
  return std::exp(-du * du - dv * dv);
}

}  // namespace

TriangleMesh MakePlate(int nx, int ny, double width, double height) {
  Require(nx >= 1 && ny >= 1, "plate: need at least one cell in each direction");
  TriangleMesh mesh;
  mesh.vertices.resize((nx + 1) * (ny + 1), 3);
  auto index = [nx](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) mesh.vertices.row(index(i, j)) << width * i / nx, height * j / ny, 0.0;
  mesh.faces = GridFaces(nx, ny, index);
  return mesh;
}

TriangleMesh MakeHexagon(int rings, double radius) {
  Require(rings >= 1, "hexagon: need at least one ring");
  // Triangular lattice a u + b v, u = (1, 0), v = (1/2, sqrt(3)/2), inside the
  // hexagon |a|, |b|, |a + b| <= rings.
  auto inside = [rings](int a, int b) { return std::abs(a) <= rings && std::abs(b) <= rings && std::abs(a + b) <= rings; };
  std::map<std::pair<int, int>, int> index;
  std::vector<std::array<double, 3>> points;
  const double h = radius / rings;
  for (int b = -rings; b <= rings; ++b)
    for (int a = -rings; a <= rings; ++a)
      if (inside(a, b)) {
        index[{a, b}] = static_cast<int>(points.size());
        points.push_back({h * (a + 0.5 * b), h * (std::sqrt(3.0) / 2.0) * b, 0.0});
      }
  std::vector<std::array<int, 3>> faces;
  for (int b = -rings; b <= rings; ++b)
    for (int a = -rings; a <= rings; ++a) {
      if (inside(a, b) && inside(a + 1, b) && inside(a, b + 1))
        faces.push_back({index[{a, b}], index[{a + 1, b}], index[{a, b + 1}]});
      if (inside(a + 1, b) && inside(a + 1, b + 1) && inside(a, b + 1))
        faces.push_back({index[{a + 1, b}], index[{a + 1, b + 1}], index[{a, b + 1}]});
    }
  TriangleMesh mesh;
  mesh.vertices.resize(points.size(), 3);
  for (size_t i = 0; i < points.size(); ++i) mesh.vertices.row(i) << points[i][0], points[i][1], points[i][2];
  mesh.faces = ToFaces(faces);
  return mesh;
}

TriangleMesh MakeCylinder(int n_around, int n_along, double radius, double height) {
  Require(n_around >= 3 && n_along >= 1, "cylinder: need n_around >= 3 and n_along >= 1");
  TriangleMesh mesh;
  mesh.vertices.resize(n_around * (n_along + 1), 3);
  auto index = [n_around](int i, int j) { return j * n_around + (i % n_around); };
  for (int j = 0; j <= n_along; ++j)
    for (int i = 0; i < n_around; ++i) {
      const double phi = 2.0 * M_PI * i / n_around;
      mesh.vertices.row(index(i, j)) << radius * std::cos(phi), radius * std::sin(phi), height * j / n_along;
    }
  // Around (increasing phi) x up (+z) is the outward normal: quads are CCW outside.
  mesh.faces = GridFaces(n_around, n_along, index);
  return mesh;
}

TriangleMesh MakeSphere(int subdivisions, double radius) {
  Require(subdivisions >= 0 && subdivisions <= 8, "sphere: subdivisions must be in [0, 8]");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                         {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                         {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                           {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                           {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                           {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : points) p.normalize();
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      points.push_back((points[a] + points[b]).normalized());
      return midpoint[key] = static_cast<int>(points.size()) - 1;
    };
    std::vector<std::array<int, 3>> refined;
    for (const auto& f : faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      refined.push_back({f[0], ab, ca});
      refined.push_back({f[1], bc, ab});
      refined.push_back({f[2], ca, bc});
      refined.push_back({ab, bc, ca});
    }
    faces.swap(refined);
  }
  TriangleMesh mesh;
  mesh.vertices.resize(points.size(), 3);
  for (size_t i = 0; i < points.size(); ++i) mesh.vertices.row(i) = radius * points[i].transpose();
  mesh.faces = ToFaces(faces);
  return mesh;
}

TriangleMesh MakeFace(int rings, double radius) {
  TriangleMesh mesh = MakeHexagon(rings, radius);
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
    // A quarter turn (a proper rotation keeps the faces counter-clockwise), then
    // narrowed; u, v are the coordinates in units of the radius.
    const double x = -0.85 * mesh.vertices(v, 1), y = mesh.vertices(v, 0);
    const double u = x / radius, w = y / radius;
    double z = 0.35 * (1.0 - 1.2 * u * u - 0.5 * w * w);  // dome
    z += 0.15 * Gaussian(u, w, 0.0, 0.02, 0.12, 0.22);    // nose
    z += 0.05 * Gaussian(u, w, 0.0, -0.42, 0.22, 0.10);   // lips
    z += 0.05 * Gaussian(u, w, 0.0, -0.72, 0.20, 0.14);   // chin
    for (double side : {-1.0, 1.0}) {
      z -= 0.06 * Gaussian(u, w, side * 0.28, 0.28, 0.14, 0.11);  // eye socket
      z += 0.04 * Gaussian(u, w, side * 0.28, 0.46, 0.18, 0.10);  // brow
    }
    mesh.vertices.row(v) << x, y, radius * z;
  }
  return mesh;
}

Positions RollPlate(const Positions& plate, double angle) {
  Require(angle > 0.0, "roll: angle must be > 0");
  const double x0 = plate.col(0).minCoeff(), width = plate.col(0).maxCoeff() - x0;
  const double radius = width / angle;
  Positions out = plate;
  for (Eigen::Index v = 0; v < plate.rows(); ++v) {
    const double phi = (plate(v, 0) - x0) / radius;
    out(v, 0) = x0 + radius * std::sin(phi);
    out(v, 2) = plate(v, 2) + radius * (1.0 - std::cos(phi));
  }
  return out;
}

Positions BendPlate(const Positions& plate, double angle, double angle_y) {
  const double x0 = plate.col(0).minCoeff(), x1 = plate.col(0).maxCoeff();
  const double y0 = plate.col(1).minCoeff(), y1 = plate.col(1).maxCoeff();
  Positions out = plate;
  for (Eigen::Index v = 0; v < plate.rows(); ++v) {
    const auto [x, dz_x] = Arc(plate(v, 0), 0.5 * (x0 + x1), x1 - x0, angle);
    const auto [y, dz_y] = Arc(plate(v, 1), 0.5 * (y0 + y1), y1 - y0, angle_y);
    out.row(v) << x, y, plate(v, 2) + dz_x + dz_y;
  }
  return out;
}

Positions TwistPlate(const Positions& plate, double angle) {
  const double x0 = plate.col(0).minCoeff(), width = plate.col(0).maxCoeff() - x0;
  Require(width > 0.0, "twist: the plate has no width");
  const double y_mid = 0.5 * (plate.col(1).minCoeff() + plate.col(1).maxCoeff());
  const double z_mid = 0.5 * (plate.col(2).minCoeff() + plate.col(2).maxCoeff());
  Positions out = plate;
  for (Eigen::Index v = 0; v < plate.rows(); ++v) {
    const double phi = angle * ((plate(v, 0) - x0) / width - 0.5);
    const double c = std::cos(phi), s = std::sin(phi);
    const double y = plate(v, 1) - y_mid, z = plate(v, 2) - z_mid;
    out(v, 1) = y_mid + c * y - s * z;
    out(v, 2) = z_mid + s * y + c * z;
  }
  return out;
}

Positions TwistCylinder(const Positions& cylinder, double angle) {
  const double z0 = cylinder.col(2).minCoeff(), height = cylinder.col(2).maxCoeff() - z0;
  Require(height > 0.0, "twist: the cylinder has no height");
  Positions out = cylinder;
  for (Eigen::Index v = 0; v < cylinder.rows(); ++v) {
    const double phi = angle * (cylinder(v, 2) - z0) / height;
    const double c = std::cos(phi), s = std::sin(phi);
    out(v, 0) = c * cylinder(v, 0) - s * cylinder(v, 1);
    out(v, 1) = s * cylinder(v, 0) + c * cylinder(v, 1);
  }
  return out;
}

Positions AddBump(const Positions& flat, double height, double width) {
  Require(width > 0.0, "bump: width must be > 0");
  Positions out = flat;
  for (Eigen::Index v = 0; v < flat.rows(); ++v) {
    const double r2 = (flat(v, 0) * flat(v, 0) + flat(v, 1) * flat(v, 1)) / (width * width);
    out(v, 2) += height * std::exp(-r2);
  }
  return out;
}

// An expression of a face from MakeFace: each vertex moves by amount * radius *
// displacement(u, w), (u, w) its position in units of the face's half height `radius`.
template <typename Displacement>
Positions Expression(const Positions& face, double amount, const char* what, Displacement displacement) {
  const double radius = 0.5 * (face.col(1).maxCoeff() - face.col(1).minCoeff());
  Require(radius > 0.0, std::string(what) + ": the face has no height");
  Positions out = face;
  for (Eigen::Index v = 0; v < face.rows(); ++v)
    out.row(v) += amount * radius * displacement(face(v, 0) / radius, face(v, 1) / radius);
  return out;
}

Positions Smile(const Positions& face, double amount) {
  return Expression(face, amount, "smile", [](double u, double w) {
    Eigen::RowVector3d d = Eigen::RowVector3d::Zero();
    for (double side : {-1.0, 1.0}) {
      d += Gaussian(u, w, side * 0.22, -0.42, 0.16, 0.14) * Eigen::RowVector3d(side * 0.04, 0.07, 0.02);  // mouth corner
      d += Gaussian(u, w, side * 0.32, -0.12, 0.18, 0.16) * Eigen::RowVector3d(0.0, 0.03, 0.04);  // cheek
    }
    return d;
  });
}

Positions Disgust(const Positions& face, double amount) {
  return Expression(face, amount, "disgust", [](double u, double w) {
    Eigen::RowVector3d d = Gaussian(u, w, 0.0, -0.30, 0.14, 0.08) * Eigen::RowVector3d(0.0, 0.05, 0.02);  // upper lip
    d += Gaussian(u, w, 0.0, -0.05, 0.10, 0.10) * Eigen::RowVector3d(0.0, 0.02, 0.01);  // nose wrinkled up
    for (double side : {-1.0, 1.0}) {
      d += Gaussian(u, w, side * 0.22, -0.42, 0.14, 0.12) * Eigen::RowVector3d(-side * 0.01, -0.06, -0.01);  // corner
      d += Gaussian(u, w, side * 0.25, 0.30, 0.16, 0.10) * Eigen::RowVector3d(-side * 0.02, -0.03, 0.01);  // brow
    }
    return d;
  });
}

Positions WindHelix(const Positions& strip, double turns, double radius, double pitch) {
  const double x0 = strip.col(0).minCoeff(), length = strip.col(0).maxCoeff() - x0;
  Require(length > 0.0 && radius > 0.0, "helix: the strip has no length or the radius is not positive");
  const double y_mid = 0.5 * (strip.col(1).minCoeff() + strip.col(1).maxCoeff());
  Positions out(strip.rows(), 3);
  for (Eigen::Index v = 0; v < strip.rows(); ++v) {
    const double s = (strip(v, 0) - x0) / length;
    const double theta = 2.0 * M_PI * turns * s;
    const double r = radius + strip(v, 2);
    out.row(v) << r * std::cos(theta), r * std::sin(theta), pitch * turns * s + strip(v, 1) - y_mid;
  }
  return out;
}

}  // namespace shellspace
