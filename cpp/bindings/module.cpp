// pathopt._core: the private extension module. Only wires the areas together.
#include <pybind11/pybind11.h>

#include "pathopt/error.hpp"

namespace py = pybind11;

void bind_model(py::module_& m);
void bind_problem(py::module_& m);

PYBIND11_MODULE(_core, m) {
    m.doc() = "libpathopt: DH robots, joint-space splines, TCP path length (radians and metres)";
    py::register_exception<pathopt::Error>(m, "Error", PyExc_ValueError);
    bind_model(m);
    bind_problem(m);
}
