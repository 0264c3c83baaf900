// Meshes and the elastic energy: read_mesh, write_mesh, energy, gradients, dissipation.
#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/dissipation.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/mesh_io.h"
#include "shellspace/reference.h"

namespace shellspace {
namespace python {

void RegisterMeshes(py::module_& m) {
  m.def(
      "read_mesh",
      [](const std::string& path) {
        const MeshData mesh = ReadMesh(path);
        return py::make_tuple(ToArray(mesh.vertices), ToArray(mesh.faces));
      },
      py::arg("path"),
      "read_mesh(path) -> (V, F)\n\n"
      "Reads an OBJ or PLY (ASCII or binary) mesh: V the n x 3 float64 vertex positions, F the m x 3\n"
      "int32 zero-based triangles (polygons fan-triangulated). Raises ValueError with the reader's\n"
      "one-line message (starting with the path) for a missing, malformed or truncated file.\n"
      "The topology is not checked here; every computation checks it.");
  m.def(
      "write_mesh",
      [](const std::string& path, const py::object& V, const py::object& F) {
        const Positions vertices = ToPositions(V, "V");
        const Faces faces = ToFaces(F);
        WriteMesh(path, vertices, faces);
      },
      py::arg("path"), py::arg("V"), py::arg("F"),
      "write_mesh(path, V, F)\n\n"
      "Writes V (n x 3 floats) and F (m x 3 integers) as OBJ or PLY (binary) by the extension of\n"
      "path, atomically (a temporary file renamed into place). ASCII output has 17 significant\n"
      "digits and binary PLY IEEE doubles: read_mesh reads every coordinate back bit for bit.");
}

namespace {

// The inputs of the energy functions: two shapes of one topology and the material.
struct EnergyCall {
  EnergyCall(const py::object& Vu, const py::object& Vd, const py::object& F, const Material& m)
      : undeformed(ToPositions(Vu, "V_undeformed")),
        topology(ToTopology(F, static_cast<int>(undeformed.rows()))),
        deformed(ToShape(Vd, "V_deformed", topology)),
        material(m) {}
  Positions undeformed;
  Topology topology;
  Positions deformed;
  Material material;
};

}  // namespace

void RegisterEnergy(py::module_& m) {
  m.def(
      "energy",
      [](const py::object& Vu, const py::object& Vd, const py::object& F, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms) {
        const EnergyCall c(Vu, Vd, F, ToMaterial(mu, lambda, bending_weight, thickness, terms, true));
        ElasticEnergyOptions options;
        options.membrane = terms != "bending";
        const EnergySplit w = ElasticEnergy(c.topology, c.undeformed, c.deformed, c.material, options);
        return ToPython(internal::EnergySummaryJson(c.topology, w, terms, options.membrane,
                                                    options.bending && c.material.bending_weight > 0.0));
      },
      py::arg("V_undeformed"), py::arg("V_deformed"), py::arg("F"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      ("energy(V_undeformed, V_deformed, F, *, mu, lambda_, bending_weight, thickness, terms) -> dict\n\n"
       "The elastic energy W[s, s~] = W_mem[s, s~] + eta W_bend[s, s~] of deforming s = V_undeformed\n"
       "into s~ = V_deformed (not symmetric; docs/energies.md):\n"
       "    W_mem = sum_t A_t Wd(g_t^-1 g~_t),\n"
       "    Wd(G) = mu/2 tr G + lambda/4 det G - (mu/2 + lambda/4) log det G - mu - lambda/4,\n"
       "    W_bend = sum_e 3 |e|^2 / (A_t1 + A_t2) (theta_e - theta~_e)^2.\n"
       "Units: membrane ~ mu * length^2; the bending term is scale-invariant. A degenerate deformed\n"
       "triangle gives +inf.\n\n"
       "Args:\n"
       "    V_undeformed, V_deformed: n x 3 float arrays of one connectivity F (m x 3 integers).\n" +
       MaterialDoc(true) +
       "\nReturns the `shellspace energy --json` summary: membrane, bending (eta * W_bend), total,\n"
       "vertices, faces, terms and model (element blocks evaluated).")
          .c_str());
  m.def(
      "gradients",
      [](const py::object& Vu, const py::object& Vd, const py::object& F, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms) {
        const EnergyCall c(Vu, Vd, F, ToMaterial(mu, lambda, bending_weight, thickness, terms, true));
        reference::Selection selection;
        selection.membrane = terms != "bending";
        selection.hessians = false;
        const reference::Derivatives d =
            reference::ElasticEnergyDerivatives(c.topology, c.undeformed, c.deformed, c.material, selection);
        auto as_shape = [](const Eigen::VectorXd& g) {
          return ToArray(Positions(Eigen::Map<const Positions>(g.data(), g.size() / 3, 3)));
        };
        return py::make_tuple(as_shape(d.grad_undeformed), as_shape(d.grad_deformed));
      },
      py::arg("V_undeformed"), py::arg("V_deformed"), py::arg("F"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      ("gradients(V_undeformed, V_deformed, F, *, mu, lambda_, bending_weight, thickness, terms)\n"
       "    -> (dW_dundeformed, dW_ddeformed)\n\n"
       "The gradients of W[s, s~] (see energy) with respect to the undeformed shape s and the\n"
       "deformed shape s~, each n x 3 like a shape (units of energy per length), hand-derived\n"
       "(shellspace/reference.h), exact to rounding.\n\n"
       "Args:\n"
       "    V_undeformed, V_deformed: n x 3 float arrays of one connectivity F (m x 3 integers).\n" +
       MaterialDoc(true))
          .c_str());
  m.def(
      "dissipation",
      [](const py::object& Vu, const py::object& Vd, const py::object& F, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms,
         const std::string& per) {
        const EnergyCall c(Vu, Vd, F, ToMaterial(mu, lambda, bending_weight, thickness, terms, false));
        if (per != "face" && per != "vertex") throw Error("per: expected face or vertex, got '" + per + "'");
        LocalDissipation d = FaceDissipation(c.topology, c.undeformed, c.deformed, c.material);
        if (per == "vertex") d = VertexDissipation(c.topology, d);
        py::dict out;
        out["area"] = ToArray(d.area);
        out["membrane"] = ToArray(d.membrane);
        out["bending"] = ToArray(d.bending);
        out["total"] = ToArray(d.total);
        return out;
      },
      py::arg("V_undeformed"), py::arg("V_deformed"), py::arg("F"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      py::arg("per") = "face",
      ("dissipation(V_undeformed, V_deformed, F, *, mu, lambda_, bending_weight, thickness, terms,\n"
       "            per='face') -> dict\n\n"
       "W[s, s~] split over the mesh (shellspace/dissipation.h), for colouring a step of a path:\n"
       "per face t, membrane_t = A_t Wd(G_t) and bending_t = eta/2 sum over t's interior edges of the\n"
       "hinge term (each hinge split half to each face); total_t = membrane_t + bending_t; area_t the\n"
       "undeformed area. per='vertex' gives each vertex a third of each face's values. The sums\n"
       "are energy()'s membrane and bending up to rounding; total / area is a density.\n\n"
       "Args:\n"
       "    V_undeformed, V_deformed: n x 3 float arrays of one connectivity F (m x 3 integers).\n" +
       MaterialDoc() +
       "    per: 'face' (m entries) or 'vertex' (n entries).\n\n"
       "Returns {'area', 'membrane', 'bending', 'total'}: float64 arrays (energies in W's units).")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
