"""The generated grasp.v1 stubs (made from proto/ by scripts/gen-python-stubs, never committed; an
installed package has them in its wheel)."""
import os
import sys

_GENERATED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_generated")
if not os.path.isdir(os.path.join(_GENERATED, "grasp")):
    raise ImportError(
        "grasp_client's generated stubs are missing: run scripts/gen-python-stubs "
        "(or build the project with CMake) first, or install the package (docs/python.md)")
# protoc's modules import each other as top-level packages (grasp.v1.types_pb2).
if _GENERATED not in sys.path:
    sys.path.insert(0, _GENERATED)

from grasp.v1 import errors_pb2, grasp_service_pb2, grasp_service_pb2_grpc, types_pb2  # noqa: E402
from grasp_health import health_pb2, health_pb2_grpc  # noqa: E402

__all__ = ["errors_pb2", "grasp_service_pb2", "grasp_service_pb2_grpc", "types_pb2", "health_pb2",
           "health_pb2_grpc"]
