// shellspace/procedural.h
//
// Procedural meshes the project generates and ships under data/, and deformations
// of them that keep the connectivity. All faces are oriented counter-clockwise seen
// from the side the normal points to (+z for flat meshes, outwards for closed ones).
#ifndef SHELLSPACE_PROCEDURAL_H_
#define SHELLSPACE_PROCEDURAL_H_

#include <array>

#include "shellspace/types.h"

namespace shellspace {

// Flat rectangular plate in the z = 0 plane, [0, width] x [0, height], with
// (nx + 1) x (ny + 1) vertices on a grid; each cell is split by alternating
// diagonals so the mesh has no preferred direction.
TriangleMesh MakePlate(int nx, int ny, double width = 1.0, double height = 1.0);

// Flat regular hexagon of circumradius `radius` in z = 0, centred at the origin,
// made of 6 * rings^2 equilateral triangles.
TriangleMesh MakeHexagon(int rings, double radius = 1.0);

// Open cylinder (a tube with two boundary loops) around the z axis, `n_around`
// vertices per ring, `n_along` + 1 rings from z = 0 to z = height.
TriangleMesh MakeCylinder(int n_around, int n_along, double radius = 0.5, double height = 1.0);

// Closed icosphere of radius `radius`: the icosahedron subdivided `subdivisions` times.
TriangleMesh MakeSphere(int subdivisions, double radius = 1.0);

// A face-like open surface: the hexagon of MakeHexagon(rings, radius) turned so that a
// corner points up (+y), narrowed to 0.85 of its width, and lifted in +z to a smooth
// relief of Gaussian bumps (a dome with nose, brows, eye sockets, lips and chin; the
// narrowest is about two edges wide at rings = 12). One boundary loop, normals +z-ish.
TriangleMesh MakeFace(int rings, double radius = 1.0);

// Deformations (same connectivity, new positions).
//
// Rolls a plate from MakePlate about an axis parallel to y so that the x-extent
// wraps by `angle` radians around a cylinder (angle = 2 pi closes it).
Positions RollPlate(const Positions& plate, double angle);
// Bends a plate isometrically along x into a circular arc of `angle` radians and
// adds a small bend along y of `angle_y` radians (0 keeps the y direction straight).
Positions BendPlate(const Positions& plate, double angle, double angle_y = 0.0);
// Twists a plate about its midline parallel to x (the line through the centre of its
// bounding box in y and z): the cross-section at x turns about it by
// angle (x - x_mid) / width, so the two ends differ by `angle` radians. Not isometric:
// a fibre at distance r from the axis stretches by sqrt(1 + (r angle / width)^2).
Positions TwistPlate(const Positions& plate, double angle);
// Twists a cylinder about the z axis by `angle` radians over its height.
Positions TwistCylinder(const Positions& cylinder, double angle);
// Adds a smooth bump of height `height` and radius `width` in z at the origin.
Positions AddBump(const Positions& flat, double height, double width);
// An expression of a face from MakeFace: the corners of the mouth pulled up, out and
// forward, the cheeks raised. `amount` scales the displacement (1: at most about 8% of
// the radius, which is half the face's height); it is localized at the mouth and the
// cheeks (on the boundary below 0.3% of its maximum).
Positions Smile(const Positions& face, double amount = 1.0);
// Another expression of a face from MakeFace, a stand-in for disgust: the corners of
// the mouth pulled down, the upper lip and the nose raised, the brows lowered and
// drawn together. `amount` as for Smile (at most about 6% of the radius), localized the
// same way.
Positions Disgust(const Positions& face, double amount = 1.0);
// Winds a strip from MakePlate (length along x, width along y) into a helical ribbon
// about the z axis: the point at x goes to the angle theta = 2 pi turns (x - x0) /
// length on the circle of radius `radius`, rising by `pitch` per turn; the strip's
// width runs along z and its z offset (a twist from TwistPlate) along the radius.
// Not isometric (the ribbon's length direction is stretched to the helix's length);
// a shape in its own right, the rest shape of the twisting strip.
Positions WindHelix(const Positions& strip, double turns, double radius, double pitch);

}  // namespace shellspace

#endif  // SHELLSPACE_PROCEDURAL_H_
