// The Python module shellspace._shellspace (imported by shellspace/__init__.py): the
// library's calculus on numpy arrays. Errors of the library (shellspace::Error, one
// line) are raised as ValueError with its message.
#include "convert.h"

PYBIND11_MODULE(_shellspace, m) {
  namespace py = pybind11;
  using namespace shellspace::python;
  m.doc() = "Geodesic calculus in the space of thin shells (the shellspace library on numpy arrays).";
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const shellspace::Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  RegisterMeshes(m);
  RegisterEnergy(m);
  RegisterGeodesics(m);
  RegisterTransport(m);
  RegisterCollections(m);
  RegisterPga(m);
  RegisterSpline(m);
}
