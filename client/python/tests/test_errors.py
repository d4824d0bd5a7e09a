"""The error details the server sends: ErrorInfo on every error, RetryInfo on a busy refusal,
under google.rpc's type URLs, and what the client makes of them."""
import grpc
import pytest

from conftest import example_batch_dict

from grasp_client import GraspClient, GraspError
from grasp_client._stubs import errors_pb2
from grasp_client.client import _retryable, retry_hint_s


class FakeError(grpc.RpcError):
    def __init__(self, code, trailers):
        self._code, self._trailers = code, trailers

    def code(self):
        return self._code

    def trailing_metadata(self):
        return self._trailers

    def details(self):
        return "busy"


def details_with_retry_info(seconds, nanos, type_url="type.googleapis.com/google.rpc.RetryInfo"):
    retry = errors_pb2.RetryInfo()
    retry.retry_delay.seconds, retry.retry_delay.nanos = seconds, nanos
    status = errors_pb2.RpcStatus(code=8)
    status.details.add(type_url=type_url, value=retry.SerializeToString())
    return status.SerializeToString()


def test_retry_hint_reads_retry_info_first_then_the_trailers():
    busy = grpc.StatusCode.RESOURCE_EXHAUSTED
    assert retry_hint_s(FakeError(busy, [("grpc-status-details-bin", details_with_retry_info(1, 250_000_000))])) == 1.25
    assert retry_hint_s(FakeError(busy, [("grpc-retry-pushback-ms", "250"), ("grasp-retry-after-ms", "100")])) == 0.25
    assert retry_hint_s(FakeError(busy, [("grasp-retry-after-ms", "100")])) == 0.1
    assert retry_hint_s(FakeError(busy, [("grpc-retry-pushback-ms", "-1")])) is None
    other = details_with_retry_info(1, 0, "type.googleapis.com/some.Other")
    assert retry_hint_s(FakeError(busy, [("grpc-status-details-bin", other)])) is None
    # gRPC's own RESOURCE_EXHAUSTED (a message too large) asks for no wait and is final
    assert not _retryable(FakeError(busy, []))
    assert _retryable(FakeError(busy, [("grpc-status-details-bin", details_with_retry_info(0, 100_000_000))]))


def test_an_invalid_request_carries_an_error_info_and_its_violations(server):
    batch = example_batch_dict()
    condition = batch["conditions"][0]["condition"]
    condition["contacts"][2]["frictionCoefficient"] = -1.0
    with GraspClient(server.address) as client:
        with pytest.raises(GraspError) as error:
            client.predict(condition)
    assert error.value.code.name == "INVALID_ARGUMENT"
    assert error.value.violations[0][0] == "condition.contacts[2].friction_coefficient"
    assert error.value.reason == "INVALID_FIELDS"
