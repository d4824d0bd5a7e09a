// grasp_client._engine: grasp.v1.GraspService in the Python process (server/local_engine.h).
// Serialised requests in, (code, message, details, response) out, so the Python side uses the
// same generated messages and result types as over gRPC (grasp_client.LocalEngine).

#include <pybind11/pybind11.h>

#include <string>

#include "server/local_engine.h"

namespace py = pybind11;

PYBIND11_MODULE(_engine, m) {
  m.doc() = "grasp.v1.GraspService in process: use grasp_client.LocalEngine";
  py::class_<grasp::server::LocalEngine>(m, "Engine")
      .def(py::init<int>(), py::arg("threads") = 0,
           "threads: the workers for batches and fits (0: one per hardware thread)")
      .def_property_readonly("threads", &grasp::server::LocalEngine::threads)
      .def(
          "call",
          [](grasp::server::LocalEngine& engine, const std::string& method,
             const py::bytes& request) {
            std::string bytes = request;
            grasp::server::LocalAnswer answer;
            {
              py::gil_scoped_release unlocked;  // other Python threads run meanwhile
              answer = engine.Call(method, bytes);
            }
            return py::make_tuple(answer.code, answer.message, py::bytes(answer.details),
                                  py::bytes(answer.response));
          },
          py::arg("method"), py::arg("request"),
          "Runs grasp.v1.GraspService's `method` on the serialised request: (status code, message, "
          "serialised google.rpc.Status details, serialised response).");
}
