"""GraspClient: predictions, batches (split in chunks, several in flight, merged in input order
with the summary recomputed exactly), the valid-focus map, and health."""
import concurrent.futures
import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional, Union

import grpc

from . import batch as batch_io
from ._stubs import errors_pb2, grasp_service_pb2 as pb, grasp_service_pb2_grpc, health_pb2, health_pb2_grpc
from ._stubs import types_pb2
from .results import BatchResult, FocusMap, Prediction, summarise_results


@dataclass
class TlsOptions:
    """TLS for the channel: the CA that signed the server's certificate (None: system roots), and
    a client certificate and key for mutual TLS."""
    ca_file: Optional[str] = None
    cert_file: Optional[str] = None
    key_file: Optional[str] = None


class GraspError(Exception):
    """A failed call: the gRPC status code, its message, and the field violations it carried."""

    def __init__(self, code: grpc.StatusCode, message: str, violations=()):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.violations = list(violations)  # (field, description)

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError, context: str = "") -> "GraspError":
        violations = []
        for key, value in (error.trailing_metadata() or ()):
            if key == "grpc-status-details-bin":
                status = errors_pb2.RpcStatus.FromString(value)
                for detail in status.details:
                    bad = errors_pb2.BadRequest()
                    if detail.Unpack(bad):
                        violations = [(v.field, v.description) for v in bad.field_violations]
        message = error.details() or ""
        return cls(error.code(), (context + ": " if context else "") + message, violations)


def _max_message_bytes(chunk_size: int) -> int:
    return 4096 * max(chunk_size, 1) + (1 << 20)  # the server's own rule


class GraspClient:
    """A client of grasp.v1.GraspService.

    address: host:port, or any gRPC target such as dns:///name:port (round-robin over replicas).
    token: sent as "authorization: Bearer <token>" on every call.
    deadline_s: per call. max_attempts: per call while the server answers UNAVAILABLE, waiting
    initial_backoff_s, then twice as long each time. chunk_size, max_in_flight: how batches are sent.
    """

    def __init__(self, address: str = "127.0.0.1:50051", *, deadline_s: float = 60.0,
                 max_attempts: int = 5, initial_backoff_s: float = 0.1, chunk_size: int = 1000,
                 max_in_flight: int = 4, tls: Optional[TlsOptions] = None, token: Optional[str] = None):
        self.address = address
        self.deadline_s = deadline_s
        self.max_attempts = max_attempts
        self.initial_backoff_s = initial_backoff_s
        self.chunk_size = chunk_size
        self.max_in_flight = max_in_flight
        self._metadata = (("authorization", f"Bearer {token}"),) if token else None
        size = _max_message_bytes(chunk_size)
        options = [("grpc.max_receive_message_length", size), ("grpc.max_send_message_length", size),
                   ("grpc.lb_policy_name", "round_robin")]
        if tls is None:
            self._channel = grpc.insecure_channel(address, options=options)
        else:
            def read(path):
                if path is None:
                    return None
                with open(path, "rb") as f:
                    return f.read()
            credentials = grpc.ssl_channel_credentials(read(tls.ca_file), read(tls.key_file),
                                                       read(tls.cert_file))
            self._channel = grpc.secure_channel(address, credentials, options=options)
        self._stub = grasp_service_pb2_grpc.GraspServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, method, request, context: str = ""):
        backoff = self.initial_backoff_s
        for attempt in range(1, self.max_attempts + 1):
            try:
                return method(request, timeout=self.deadline_s, metadata=self._metadata)
            except grpc.RpcError as error:
                if error.code() != grpc.StatusCode.UNAVAILABLE or attempt == self.max_attempts:
                    raise GraspError.from_rpc_error(error, context) from None
                time.sleep(backoff)
                backoff *= 2

    # Single predictions ------------------------------------------------------------------------
    def predict_message(self, request: pb.PredictGraspRequest) -> pb.PredictGraspResponse:
        return self._call(self._stub.PredictGrasp, request)

    def predict(self, condition: Union[types_pb2.GraspCondition, dict, pb.PredictGraspRequest]) -> Prediction:
        """One prediction. `condition` is a GraspCondition, its proto3-JSON dict, or a request."""
        if isinstance(condition, pb.PredictGraspRequest):
            request = condition
        elif isinstance(condition, dict):
            request = batch_io.load_condition({"condition": condition})
        else:
            request = pb.PredictGraspRequest(condition=condition)
        return Prediction.from_message(self.predict_message(request).prediction)

    # Batches -----------------------------------------------------------------------------------
    def evaluate_message(self, request: pb.EvaluateConditionsRequest,
                         progress: Optional[Callable[[int, int], None]] = None
                         ) -> pb.EvaluateConditionsResponse:
        """The batch in chunks of chunk_size, up to max_in_flight at once, merged in input order;
        the summary is recomputed over the whole batch exactly as the server computes it."""
        n = len(request.conditions)
        starts = list(range(0, n, self.chunk_size)) or [0]
        chunks = []
        for start in starts:
            chunk = pb.EvaluateConditionsRequest()
            chunk.options.CopyFrom(request.options)
            chunk.conditions.extend(request.conditions[start:start + self.chunk_size])
            chunks.append(chunk)
        if len(chunks) == 1:
            return self._call(self._stub.EvaluateConditions, chunks[0])
        done = [0]
        lock = threading.Lock()

        def send(k):
            response = self._call(self._stub.EvaluateConditions, chunks[k],
                                  f"chunk {k + 1} of {len(chunks)}")
            with lock:
                done[0] += 1
                if progress:
                    progress(done[0], len(chunks))
            return response

        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, self.max_in_flight)) as pool:
            futures = [pool.submit(send, k) for k in range(len(chunks))]
            try:
                responses = [f.result() for f in futures]
            except GraspError:
                for f in futures:
                    f.cancel()
                raise
        merged = pb.EvaluateConditionsResponse()
        for r in responses:
            merged.results.extend(r.results)
        merged.summary.CopyFrom(summarise_results(merged.results))
        return merged

    def evaluate(self, batch: Union[pb.EvaluateConditionsRequest, dict, str],
                 progress: Optional[Callable[[int, int], None]] = None) -> BatchResult:
        """A batch (request message, proto3-JSON dict, or path of a JSON file) evaluated."""
        request = batch if isinstance(batch, pb.EvaluateConditionsRequest) else batch_io.load_batch(batch)
        return BatchResult(self.evaluate_message(request, progress))

    # The valid-focus map -----------------------------------------------------------------------
    def valid_focus_map(self, contacts, grid: Optional[dict] = None) -> FocusMap:
        """Fig. 3 for three contacts (Contact messages or proto3-JSON dicts). grid: dict with
        u_min_m, u_max_m, v_min_m, v_max_m, u_count, v_count (default: 100 x 100 over +-60 mm)."""
        request = pb.ComputeValidFocusMapRequest()
        for c in contacts:
            if isinstance(c, dict):
                batch_io.json_format.ParseDict(c, request.contacts.add())
            else:
                request.contacts.add().CopyFrom(c)
        if grid:
            for key, value in grid.items():
                setattr(request.grid, key, value)
        return FocusMap.from_message(self._call(self._stub.ComputeValidFocusMap, request))

    def health(self, service: str = "") -> bool:
        """True when grpc.health.v1 answers SERVING."""
        response = self._call(self._health.Check, health_pb2.HealthCheckRequest(service=service))
        return response.status == health_pb2.HealthCheckResponse.SERVING
