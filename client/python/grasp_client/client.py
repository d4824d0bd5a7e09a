"""GraspClient: predictions, batches (split in chunks, several in flight, merged in input order
with the summary recomputed exactly), the valid-focus map, and health."""
import concurrent.futures
import itertools
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence, Union

import grpc
from google.protobuf.message import DecodeError

from . import batch as batch_io
from ._stubs import errors_pb2, grasp_service_pb2 as pb, grasp_service_pb2_grpc, health_pb2, health_pb2_grpc
from ._stubs import types_pb2
from .comparison_candidates import Candidate, comparison_candidates
from .enum_names import parse_enum_name
from .results import BatchResult, FocusMap, ModelComparison, Prediction, WeightFit, merge_summaries


@dataclass
class TlsOptions:
    """TLS for the channel: the CA that signed the server's certificate (None: system roots), and
    a client certificate and key for mutual TLS."""
    ca_file: Optional[str] = None
    cert_file: Optional[str] = None
    key_file: Optional[str] = None


class GraspError(Exception):
    """A failed call: the gRPC status code, its message, the field violations it carried, and the
    server's ErrorInfo: `reason` (e.g. "SERVER_BUSY", listed in docs/api.md; "" for gRPC's own
    errors) and `metadata` (dict)."""

    def __init__(self, code: grpc.StatusCode, message: str, violations=(), reason: str = "", metadata=None):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.violations = list(violations)  # (field, description)
        self.reason = reason
        self.metadata = dict(metadata or {})

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError, context: str = "", unanswered_at: str = "") -> "GraspError":
        """The failure of a call; `unanswered_at` (an address) when no server answered it, said as
        "no grasp-server answering at ADDRESS (is it running?)" before gRPC's own detail."""
        details_bin = b""
        for key, value in (error.trailing_metadata() or ()):
            if key == "grpc-status-details-bin":
                details_bin = value
        message = error.details() or ""
        if unanswered_at:
            message = f"no grasp-server answering at {unanswered_at} (is it running?): {message}"
        return cls.from_status(error.code(), message, details_bin, context)

    @classmethod
    def from_status(cls, code: Union[grpc.StatusCode, int], message: str, details_bin: bytes = b"",
                    context: str = "") -> "GraspError":
        """The failure with status `code` (a grpc.StatusCode or its number) and `message`, its field
        violations and ErrorInfo read from `details_bin` (a grpc-status-details-bin value: a
        serialised google.rpc.Status), as a server's call or LocalEngine answers it."""
        if not isinstance(code, grpc.StatusCode):
            code = next((c for c in grpc.StatusCode if c.value[0] == code), grpc.StatusCode.UNKNOWN)
        violations, info = [], None
        if details_bin:
            bad = _detail(details_bin, "BadRequest", errors_pb2.BadRequest)
            if bad is not None:
                violations = [(v.field, v.description) for v in bad.field_violations]
            info = _detail(details_bin, "ErrorInfo", errors_pb2.ErrorInfo)
        return cls(code, (context + ": " if context else "") + message, violations,
                   info.reason if info else "", info.metadata if info else None)


def _detail(details_bin: bytes, name: str, message_type):
    """The detail `name` (e.g. "RetryInfo") of a grpc-status-details-bin value, as `message_type`:
    packed under google.rpc's type URL (or grasp.v1's, from older servers); None if absent."""
    try:
        status = errors_pb2.RpcStatus.FromString(details_bin)
    except DecodeError:  # not a status: no details
        return None
    for detail in status.details:
        if detail.type_url in (f"type.googleapis.com/google.rpc.{name}", f"type.googleapis.com/grasp.v1.{name}"):
            return message_type.FromString(detail.value)
    return None


def _max_message_bytes(chunk_size: int) -> int:
    return 4096 * max(chunk_size, 1) + (1 << 20)  # the server's own rule


def retry_hint_s(error: grpc.RpcError) -> Optional[float]:
    """The wait, in seconds, a refusal asks for before a retry: the RetryInfo detail's delay, else
    the grpc-retry-pushback-ms (gRFC A6) or grasp-retry-after-ms trailer; None when it asks none."""
    trailers = dict(error.trailing_metadata() or ())
    if "grpc-status-details-bin" in trailers:
        retry = _detail(trailers["grpc-status-details-bin"], "RetryInfo", errors_pb2.RetryInfo)
        if retry is not None and retry.retry_delay.seconds >= 0 and retry.retry_delay.nanos >= 0:
            return retry.retry_delay.seconds + retry.retry_delay.nanos / 1e9
    for key in ("grpc-retry-pushback-ms", "grasp-retry-after-ms"):
        value = trailers.get(key)
        if isinstance(value, str) and value.isdigit():
            return int(value) / 1000.0
    return None


def _retryable(error: grpc.RpcError) -> bool:
    """Every grasp.v1 method is a pure function of its request, so a call may be repeated. Retried:
    UNAVAILABLE (no server, or one draining); CANCELLED, which this client never causes itself, so
    it comes from a server going away with the call received but not started; RESOURCE_EXHAUSTED
    when the server says it is busy (it then asks for a wait: retry_hint_s). gRPC's own
    RESOURCE_EXHAUSTED (message too large) is final."""
    if error.code() in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.CANCELLED):
        return True
    return error.code() == grpc.StatusCode.RESOURCE_EXHAUSTED and retry_hint_s(error) is not None


def _host_port_error(host_port: str, shown: str) -> str:
    """"" when `host_port` is HOST:PORT or [IPV6]:PORT with a port in 1..65535, else what is wrong
    with it, naming `shown`."""
    quoted = f'address "{shown}"'
    if host_port.startswith("["):
        close = host_port.find("]")
        if close < 0:
            return f"{quoted} lacks the ']' after its IPv6 address"
        host, rest = host_port[1:close], host_port[close + 1:]
        if not rest:
            return f"{quoted} has no port (e.g. {shown}:50051)"
        if not rest.startswith(":"):
            return f"{quoted}: expected :PORT after ']'"
        port = rest[1:]
    else:
        host, colon, port = host_port.rpartition(":")
        if not colon:
            return f"{quoted} has no port (HOST:PORT, e.g. {shown}:50051)"
        if ":" in host:
            return f"{quoted}: an IPv6 address goes in brackets, e.g. [::1]:50051"
    if not host:
        return f"{quoted} has no host before its port"
    if not (port.isascii() and port.isdigit() and len(port) <= 5 and 1 <= int(port) <= 65535):
        return f'{quoted}: port "{port}" is not in 1-65535'
    return ""


def _target_error(target: str) -> str:
    """"" when `target` is one that split_addresses accepts (the rules of grasp-client's
    AddressError, client/cpp/grasp_client.h), else what is wrong with it."""
    for scheme in ("unix:", "unix-abstract:"):  # a socket's path: no port
        if target.startswith(scheme):
            return "" if len(target) > len(scheme) else f'address "{target}" has no socket path'
    for scheme in ("ipv4:", "ipv6:"):  # a list of HOST:PORT
        if target.startswith(scheme):
            parts = target[len(scheme):].split(",")
            if parts[-1] == "":
                parts.pop()
            if not parts:
                return f'address "{target}" lists no address'
            return next((e for e in (_host_port_error(p, p) for p in parts) if e), "")
    if target.startswith("dns:"):  # dns:[//AUTHORITY/]HOST:PORT
        name = target[len("dns:"):]
        if name.startswith("//"):
            slash = name.find("/", 2)
            if slash < 0:
                return f'address "{target}": expected dns:///HOST:PORT'
            name = name[slash + 1:]
        return _host_port_error(name, target)
    if "://" in target:  # another resolver's URI (xds:///...): gRPC's
        return ""
    return _host_port_error(target, target)


def split_addresses(address: Union[str, Sequence[str]]) -> List[str]:
    """The targets in `address`: a string with commas between targets, or a sequence of them. A
    gRPC address list ("ipv4:a:1,b:2", also ipv6:) is one target, balanced with round_robin.
    ValueError, naming the target, unless every one is HOST:PORT or [IPV6]:PORT with a port in
    1..65535 (a host without a port is an error: gRPC would take 443), dns:[//AUTHORITY/]HOST:PORT,
    an ipv4:/ipv6: list of those, unix:PATH or unix-abstract:NAME; another resolver's URI
    (SCHEME://...) is left to gRPC."""
    if isinstance(address, str) and address.startswith(("ipv4:", "ipv6:")):
        targets = [address]
    else:
        parts = address.split(",") if isinstance(address, str) else list(address)
        targets = [p.strip() for p in parts if p and p.strip()]
    if not targets:
        raise ValueError(f"no server address in {address!r}")
    for target in targets:
        error = _target_error(target)
        if error:
            raise ValueError(error)
    return targets


@dataclass
class BatchSpread:
    """How the last batch was spread: per replica (in address order), the chunks it answered and
    the attempts that failed there with UNAVAILABLE and were retried on another."""
    addresses: List[str] = field(default_factory=list)
    chunks_served: List[int] = field(default_factory=list)
    chunks_retried: List[int] = field(default_factory=list)


class _GraspMethods:
    """The public methods of GraspClient and LocalEngine: each builds its grasp.v1 request and
    wraps the response in the result types; the subclass answers `_call(method, request)` (a
    grasp.v1 method's name and request message: its response message, or GraspError) and
    `evaluate_message`."""

    def _call(self, method: str, request, context: str = ""):
        raise NotImplementedError

    def evaluate_message(self, request: pb.EvaluateConditionsRequest,
                         progress: Optional[Callable[[int, int], None]] = None
                         ) -> pb.EvaluateConditionsResponse:
        raise NotImplementedError

    # Single predictions ------------------------------------------------------------------------
    def predict_message(self, request: pb.PredictGraspRequest) -> pb.PredictGraspResponse:
        return self._call("PredictGrasp", request)

    def predict(self, condition: Union[types_pb2.GraspCondition, pb.BatchCondition, dict, pb.PredictGraspRequest],
                options: Union[pb.BatchOptions, dict, None] = None) -> Prediction:
        """One prediction. `condition` is a GraspCondition, a batch's BatchCondition, its proto3-JSON
        dict, or a PredictGraspRequest.

        A condition taken from a batch means what the batch's options make of it (the weights, the
        load from gravity, the grip force, the model, the stability settings it does not give
        itself): pass them as `options` (`batch.options`, a BatchOptions or its proto3-JSON dict).
        Without them the condition is predicted alone, which for a batch's condition that relies on
        its options is another question (without a load or a grip force the forces are all zero).
        With `options`, the server applies them exactly as in EvaluateConditions (a one-condition
        batch). The average posture (POSTURE_MODE_AVERAGE) depends on every condition of the
        batch: that raises ValueError; use predict_batch_condition(batch, ...) instead."""
        if isinstance(condition, pb.BatchCondition):
            condition = condition.condition
        if options is not None:
            if isinstance(condition, pb.PredictGraspRequest):
                raise ValueError("predict: options apply to a condition, not to a PredictGraspRequest")
            batch = pb.EvaluateConditionsRequest()
            if isinstance(condition, dict):
                batch_io.json_format.ParseDict(condition, batch.conditions.add().condition)
            else:
                batch.conditions.add().condition.CopyFrom(condition)
            if isinstance(options, dict):
                batch_io.json_format.ParseDict(options, batch.options)
            else:
                batch.options.CopyFrom(options)
            if batch.options.posture_mode == pb.POSTURE_MODE_AVERAGE:
                raise ValueError("predict: the average posture (POSTURE_MODE_AVERAGE) is the whole batch's; "
                                 "use predict_batch_condition(batch, index) or evaluate(batch)")
            return self._prediction_of(self.evaluate_message(batch).results[0], "predict")
        if isinstance(condition, pb.PredictGraspRequest):
            request = condition
        elif isinstance(condition, dict):
            request = batch_io.load_condition({"condition": condition})
        else:
            request = pb.PredictGraspRequest(condition=condition)
        return Prediction.from_message(self.predict_message(request).prediction)

    def predict_batch_condition(self, batch: Union[pb.EvaluateConditionsRequest, dict, str],
                                which: Union[int, str]) -> Prediction:
        """The prediction of one condition of a batch (request, proto3-JSON dict or JSON file path),
        with the batch's options, as EvaluateConditions gives it: `which` is its index or its id.
        One condition is sent, except with the average posture, which needs the whole batch."""
        request = batch if isinstance(batch, pb.EvaluateConditionsRequest) else batch_io.load_batch(batch)
        if isinstance(which, str):
            ids = [c.id for c in request.conditions]
            if which not in ids:
                raise ValueError(f"predict_batch_condition: no condition with id {which!r}")
            index = ids.index(which)
        else:
            index = int(which)
            if not 0 <= index < len(request.conditions):
                raise ValueError(f"predict_batch_condition: index {index} outside 0..{len(request.conditions) - 1}")
        if request.options.posture_mode != pb.POSTURE_MODE_AVERAGE:
            return self.predict(request.conditions[index], options=request.options)
        return self._prediction_of(self.evaluate_message(request).results[index], "predict_batch_condition")

    @staticmethod
    def _prediction_of(result: pb.ConditionResult, context: str) -> Prediction:
        """The prediction of one batch result, or its failure as a GraspError."""
        if result.status.code != 0:
            code = next((c for c in grpc.StatusCode if c.value[0] == result.status.code), grpc.StatusCode.UNKNOWN)
            raise GraspError(code, f"{context}: {result.status.message}",
                             [(v.field, v.description) for v in result.status.field_violations])
        return Prediction.from_message(result.prediction)

    def sweep_grip_force(self, condition: Union[types_pb2.GraspCondition, dict], grip_forces_n) -> List[Prediction]:
        """The condition (a GraspCondition or its proto3-JSON dict) predicted at each grip force in
        `grip_forces_n` (N), the posture solved once (SweepGripForce): the convergence of Fig. 8."""
        if isinstance(condition, dict):
            condition = batch_io.load_condition({"condition": condition}).condition
        request = pb.SweepGripForceRequest(condition=condition, grip_forces_n=[float(g) for g in grip_forces_n])
        return [Prediction.from_message(p) for p in self._call("SweepGripForce", request).predictions]

    def evaluate(self, batch: Union[pb.EvaluateConditionsRequest, dict, str],
                 progress: Optional[Callable[[int, int], None]] = None) -> BatchResult:
        """A batch (request message, proto3-JSON dict, or path of a JSON file) evaluated."""
        request = batch if isinstance(batch, pb.EvaluateConditionsRequest) else batch_io.load_batch(batch)
        return BatchResult(self.evaluate_message(request, progress))

    # Fitting K --------------------------------------------------------------------------------
    def fit_weights(self, batch: Union[pb.EvaluateConditionsRequest, dict, str],
                    free_joints: Optional[Sequence[int]] = None, extra_starts: Sequence[Sequence[float]] = (),
                    max_evaluations_per_start: int = 0, per_subject: bool = False,
                    stall_evaluations: int = 0) -> WeightFit:
        """The diagonal K whose minimum-torque predictions best match the batch's observed forces
        (FitWeights; one call, no chunks). `batch` as for evaluate, every condition with observed
        forces; its options.weights give the weights that stay fixed. `free_joints`: indices 0..11
        of the weights to fit (default all); `extra_starts`: more starting K's (12 values each);
        `max_evaluations_per_start` (0: 3,000); `stall_evaluations`: a start's derivative-free
        search ends after this many evaluations without lowering its mean error by 1e-5 rad (0: the
        server's 200; at least max_evaluations_per_start: never); `per_subject`: also fit each
        subject's conditions alone (WeightFit.per_subject)."""
        source = batch if isinstance(batch, pb.EvaluateConditionsRequest) else batch_io.load_batch(batch)
        request = pb.FitWeightsRequest(max_evaluations_per_start=int(max_evaluations_per_start),
                                       per_subject=bool(per_subject),
                                       stall_evaluations=int(stall_evaluations))
        request.conditions.extend(source.conditions)
        request.options.CopyFrom(source.options)
        request.free_joints.extend(int(j) for j in (free_joints or []))
        for start in extra_starts:
            request.extra_starts.add().values.extend(float(v) for v in start)
        return WeightFit.from_message(self._call("FitWeights", request))

    # Comparing models ---------------------------------------------------------------------------
    def compare_models(self, batch: Union[pb.EvaluateConditionsRequest, dict, str],
                       candidates: Union[str, Sequence[Candidate]], *,
                       validation: Union[str, int] = "leave-one-condition-out", folds: int = 0,
                       fold_seed: int = 0, bootstrap_samples: int = 0, bootstrap_seed: int = 0,
                       confidence: float = 0.0, max_evaluations_per_start: int = 0) -> ModelComparison:
        """Which candidate model predicts the batch's held-out conditions best, by how much and how
        sure (CompareModels; one call, no chunks): cross-validated mean angular errors with
        bootstrap confidence intervals, paired differences, and the same per subject. `batch` as for
        evaluate, every condition with observed forces (and, for leave-one-subject-out, a subject);
        its conditions and options are sent. `candidates`: grasp.v1.ComparisonCandidate messages,
        their proto3-JSON dicts, or short names of common ones ("Kb", "Kh", "virtual-finger",
        "fitted-K", "fitted-margin", "fitted-lambda": comparison_candidates.py), also as one
        comma-separated string. `validation`: "leave-one-condition-out" (or "loo"), "k-fold"
        (`folds` folds, 0: the server's 5, shuffled by `fold_seed`) or "leave-one-subject-out" (or
        "loso"), or a grasp.v1.ValidationScheme value. `bootstrap_samples` (0: the server's 2,000),
        `bootstrap_seed` and `confidence` (0: 0.95) shape the intervals; `max_evaluations_per_start`
        bounds each fit of a fitted K (0: 3,000). ValueError for an unknown name."""
        source = batch if isinstance(batch, pb.EvaluateConditionsRequest) else batch_io.load_batch(batch)
        scheme = validation if isinstance(validation, int) else parse_enum_name(
            pb.ValidationScheme, validation, "compare_models: validation")
        request = pb.CompareModelsRequest(
            validation=scheme, fold_count=int(folds), fold_seed=int(fold_seed), bootstrap_samples=int(bootstrap_samples),
            bootstrap_seed=int(bootstrap_seed), confidence=float(confidence),
            max_evaluations_per_start=int(max_evaluations_per_start))
        request.conditions.extend(source.conditions)
        request.options.CopyFrom(source.options)
        request.candidates.extend(comparison_candidates(candidates))
        return ModelComparison.from_message(self._call("CompareModels", request), request)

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
        return FocusMap.from_message(self._call("ComputeValidFocusMap", request))



def split_batch(request: pb.EvaluateConditionsRequest, chunk_size: int) -> List[pb.EvaluateConditionsRequest]:
    """The batch in chunks of chunk_size conditions (at least one chunk), each with its options."""
    chunks = []
    for start in list(range(0, len(request.conditions), chunk_size)) or [0]:
        chunk = pb.EvaluateConditionsRequest()
        chunk.options.CopyFrom(request.options)
        chunk.conditions.extend(request.conditions[start:start + chunk_size])
        chunks.append(chunk)
    return chunks


def merge_responses(responses: Sequence[pb.EvaluateConditionsResponse]) -> pb.EvaluateConditionsResponse:
    """The chunks' responses as the whole batch's: the results in order, the summary merged, and each
    subject's summaries merged by subject (in the order the subjects first appear)."""
    if len(responses) == 1:
        return responses[0]
    merged = pb.EvaluateConditionsResponse()
    of_subject = {}  # subject -> its chunks' summaries; dicts keep the order of first appearance
    for r in responses:
        merged.results.extend(r.results)
        for s in r.per_subject:
            of_subject.setdefault(s.subject, []).append(s.summary)
    merged.summary.CopyFrom(merge_summaries(r.summary for r in responses))
    for subject, summaries in of_subject.items():
        merged.per_subject.add(subject=subject).summary.CopyFrom(merge_summaries(summaries))
    return merged


class GraspClient(_GraspMethods):
    """A client of grasp.v1.GraspService.

    address: host:port, any gRPC target such as dns:///name:port (per-call round robin over every
    address the name resolves to), or several targets (a list, or one string with commas): one
    channel each; calls and batch chunks are spread over them in turn, and a call that gets
    UNAVAILABLE is retried on the next, so a replica that goes away loses nothing.
    token: sent as "authorization: Bearer <token>" on every call.
    deadline_s: per call, its retries and the waits between them included; a call that no server
    answers ends within it, saying "no grasp-server answering at ADDRESS (is it running?)" and gRPC's
    detail. An address must name its port (see split_addresses).
    max_attempts: per call while the server answers UNAVAILABLE or busy, waiting initial_backoff_s,
    then twice as long each time. chunk_size, max_in_flight: how batches are sent.
    """

    def __init__(self, address: Union[str, Sequence[str]] = "127.0.0.1:50051", *, deadline_s: float = 60.0,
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
                   ("grpc.lb_policy_name", "round_robin"),
                   # reconnect soon after a server comes back (gRPC's default waits 1 s and more);
                   # grpc.min_reconnect_backoff_ms stays at its default: gRPC core reads it as the
                   # time a connection attempt may take (20 s), and at 100 ms a busy server's
                   # handshake was cut ("tcp handshaker shutdown") on every retry
                   ("grpc.initial_reconnect_backoff_ms", 100), ("grpc.max_reconnect_backoff_ms", 2000)]
        credentials = None
        if tls is not None:
            def read(path):
                if path is None:
                    return None
                with open(path, "rb") as f:
                    return f.read()
            credentials = grpc.ssl_channel_credentials(read(tls.ca_file), read(tls.key_file),
                                                       read(tls.cert_file))
        self.addresses = split_addresses(address)  # ValueError when malformed
        self._channels = [grpc.insecure_channel(a, options=options) if credentials is None
                          else grpc.secure_channel(a, credentials, options=options)
                          for a in self.addresses]
        self._stubs = [grasp_service_pb2_grpc.GraspServiceStub(c) for c in self._channels]
        self._health = [health_pb2_grpc.HealthStub(c) for c in self._channels]
        self._turn = itertools.count()
        self.last_spread = BatchSpread()

    def close(self):
        for channel in self._channels:
            channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, method: str, request, context: str = "", first: Optional[int] = None,
              stubs=None, channels=None, on_served=None, on_retry=None):
        """Calls `method` of the stubs, starting at replica `first` (default: the next in turn) and
        moving to the next replica on each UNAVAILABLE; after a round of failures it waits. The
        call ends within deadline_s, its retries and waits included. `channels`: the indices in
        self.addresses of `stubs`' channels (default: this client's stubs), to name the address
        that no server answered."""
        stubs = self._stubs if stubs is None else stubs
        channels = range(len(self._stubs)) if channels is None else channels
        replicas = len(stubs)
        start = next(self._turn) % replicas if first is None else first
        backoff = self.initial_backoff_s
        deadline = time.monotonic() + self.deadline_s
        for attempt in range(1, self.max_attempts + 1):
            replica = (start + attempt - 1) % replicas
            try:
                timeout = max(deadline - time.monotonic(), 0.0)
                response = getattr(stubs[replica], method)(request, timeout=timeout, metadata=self._metadata)
                if on_served:
                    on_served(replica)
                return response
            except grpc.RpcError as error:
                # another replica at once; the same one after the backoff, and at least as long as
                # the server asked (RetryInfo / grpc-retry-pushback-ms)
                wait = max(backoff, retry_hint_s(error) or 0.0) if attempt % replicas == 0 else 0.0
                if (not _retryable(error) or attempt == self.max_attempts
                        or time.monotonic() + wait >= deadline):
                    channel = channels[replica]
                    raise GraspError.from_rpc_error(
                        error, context, self.addresses[channel] if self._unanswered(error, channel) else ""
                    ) from None
                if on_retry:
                    on_retry(replica)
                if wait:
                    time.sleep(wait)
                    backoff = min(2 * backoff, 5.0)

    def _unanswered(self, error: grpc.RpcError, channel: int) -> bool:
        """No server answered: UNAVAILABLE (nothing listening, the connection failed or was
        refused, or a server draining), or a deadline that passed while channel `channel` was
        still trying to connect (a stopped server, a host that drops packets)."""
        if error.code() == grpc.StatusCode.UNAVAILABLE:
            return True
        if error.code() != grpc.StatusCode.DEADLINE_EXCEEDED:
            return False
        # grpc.Channel has no public getter of its state (subscribe() starts a thread that can hang
        # the interpreter's exit when a client is not closed), hence the C core channel's own,
        # which C++ calls GetState(false); without it the message stays gRPC's alone.
        try:
            state = self._channels[channel]._channel.check_connectivity_state(False)
        except Exception:  # noqa: BLE001 - another grpcio's internals
            return False
        return state in (grpc.ChannelConnectivity.CONNECTING.value[0],
                         grpc.ChannelConnectivity.TRANSIENT_FAILURE.value[0])

    # Batches -----------------------------------------------------------------------------------
    def evaluate_message(self, request: pb.EvaluateConditionsRequest,
                         progress: Optional[Callable[[int, int], None]] = None
                         ) -> pb.EvaluateConditionsResponse:
        """The batch in chunks of chunk_size, up to max_in_flight at once, merged in input order;
        the summary is recomputed over the whole batch exactly as the server computes it. Chunk k
        goes first to replica k mod n (see the class); last_spread then says who served what."""
        chunks = split_batch(request, self.chunk_size)
        replicas = len(self._stubs)
        spread = BatchSpread(list(self.addresses), [0] * replicas, [0] * replicas)
        self.last_spread = spread
        done = [0]
        lock = threading.Lock()

        def served(replica):
            with lock:
                spread.chunks_served[replica] += 1

        def retried(replica):
            with lock:
                spread.chunks_retried[replica] += 1

        if len(chunks) == 1:
            return self._call("EvaluateConditions", chunks[0], on_served=served, on_retry=retried)

        def send(k):
            response = self._call("EvaluateConditions", chunks[k], f"chunk {k + 1} of {len(chunks)}",
                                  first=k % replicas, on_served=served, on_retry=retried)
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
        return merge_responses(responses)

    def health(self, service: str = "") -> bool:
        """True when grpc.health.v1 answers SERVING on every replica."""
        request = health_pb2.HealthCheckRequest(service=service)
        return all(self._call("Check", request, first=0, stubs=[stub], channels=[i]).status
                   == health_pb2.HealthCheckResponse.SERVING for i, stub in enumerate(self._health))
