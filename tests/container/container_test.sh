#!/usr/bin/env bash
# The container test: builds the image (its build runs the unit tests), starts a container with a
# published loopback port, waits until its HEALTHCHECK passes, sends the bundled batch from the
# host with the C++ client, compares the result with a grasp-server run outside the container,
# then stops the container (SIGTERM to the server as PID 1) and checks that it exits promptly with
# status 0; then plays deploy/kubernetes from the same image with tests/container/kube_play_test.sh
# (podman only: under docker it says it did not run it). Fails on anything else.
#   tests/container/container_test.sh BUILD_DIR      (BUILD_DIR: a host build, e.g. build/dev)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:?usage: container_test.sh BUILD_DIR}
client=$build/client/cpp/grasp-client
server=$build/server/grasp-server
image=grasp-server:test
name=grasp-container-test-$$
work=$(mktemp -d)
host_server=
cleanup() {
  [[ -n $host_server ]] && kill -TERM "$host_server" 2>/dev/null && wait "$host_server" 2>/dev/null || true
  [[ -n ${engine:-} ]] && "$engine" rm -f "$name" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "container test: FAILED: $*" >&2
  if [[ -n ${engine:-} ]] && "$engine" container exists "$name" 2>/dev/null; then
    "$engine" logs "$name" 2>&1 | tail -n 20 >&2
  fi
  exit 1
}

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

engine=$(scripts/container-engine)
start=$(date +%s)
scripts/container-image "$image" >"$work/build.log" 2>&1 || { tail -n 40 "$work/build.log" >&2; fail "the image did not build"; }
echo "container test: image $image built with $engine in $(( $(date +%s) - start )) s (unit tests passed inside)"
size=$("$engine" image inspect --format '{{.Size}}' "$image")
echo "container test: image size $((size / 1000000)) MB"

port=$(free_port)
http_port=$(free_port)
while [[ $http_port == "$port" ]]; do http_port=$(free_port); done
# (podman without systemd says it cannot schedule health checks; they are run below instead)
"$engine" run -d --name "$name" -p "127.0.0.1:$port:50051" -p "127.0.0.1:$http_port:8080" "$image" \
  >/dev/null 2>"$work/run.log" \
  || { cat "$work/run.log" >&2; fail "the container did not start"; }

# Healthy: the image's own HEALTHCHECK (grasp-client health inside the container) passes.
healthy=0
for _ in $(seq 100); do
  if [[ $engine == podman ]]; then
    # podman runs health checks from systemd timers, absent here: run the image's check directly.
    podman healthcheck run "$name" >/dev/null 2>&1 && { healthy=1; break; }
  else
    [[ $(docker inspect --format '{{.State.Health.Status}}' "$name") == healthy ]] && { healthy=1; break; }
  fi
  [[ $("$engine" inspect --format '{{.State.Running}}' "$name") == true ]] || fail "the container exited"
  sleep 0.2
done
((healthy)) || fail "the container did not become healthy"
[[ $("$engine" inspect --format '{{.Config.User}}' "$name") != "" ]] || fail "the image runs as root"
[[ $("$engine" exec "$name" id -u) != 0 ]] || fail "the server runs as root"
echo "container test: healthy on 127.0.0.1:$port, running as uid $("$engine" exec "$name" id -u)"

"$client" evaluate data/example-batch.json --json --address "127.0.0.1:$port" >"$work/container.json" \
  || fail "the batch through the published port failed"

# The HTTP/JSON API and the viewer through the published HTTP port (three.js from the image's
# libjs-three): the batch's answer is the gRPC port's.
curl -sf -m 60 -X POST "http://127.0.0.1:$http_port/v1/grasp:evaluate" -H "Content-Type: application/json" \
  --data-binary @data/example-batch.json >"$work/container-http.json" || fail "the JSON API through the published port failed"
/usr/bin/python3 tests/container/compare_results.py "$work/container-http.json" "$work/container.json" \
  || fail "the JSON API's results differ from the gRPC port's"
[[ $(curl -sf -m 5 "http://127.0.0.1:$http_port/healthz") == *'"SERVING"'* ]] || fail "/healthz is not SERVING"
# (each page is read whole before it is matched: with pipefail, grep -q leaving at its first match
# fails a curl that still writes)
page=$(curl -sf -m 5 "http://127.0.0.1:$http_port/") || fail "no viewer page at /"
[[ ${page,,} == *"<html"* ]] || fail "the page at / is not HTML"
curl -sf -m 5 -o /dev/null "http://127.0.0.1:$http_port/vendor/three/three.min.js" || fail "the image serves no three.js"
echo "container test: the HTTP/JSON API and the viewer answer on 127.0.0.1:$http_port"

# The same batch through a server outside the container.
host_port=$(free_port)
"$server" --address "127.0.0.1:$host_port" --metrics-address "" --http-address "" --log-level warn 2>"$work/host.log" &
host_server=$!
for _ in $(seq 100); do
  "$client" health --address "127.0.0.1:$host_port" --retries 1 >/dev/null 2>&1 && break
  kill -0 "$host_server" 2>/dev/null || { cat "$work/host.log" >&2; fail "the host server exited"; }
  sleep 0.1
done
"$client" evaluate data/example-batch.json --json --address "127.0.0.1:$host_port" >"$work/host.json"
/usr/bin/python3 tests/container/compare_results.py "$work/container.json" "$work/host.json" \
  || fail "the container's results differ from the host's"

# SIGTERM to PID 1: the server drains and exits 0, well before the engine would SIGKILL it.
stop_start=$(date +%s%N)
"$engine" stop -t 30 "$name" >/dev/null 2>>"$work/run.log"
stop_ms=$(( ($(date +%s%N) - stop_start) / 1000000 ))
code=$("$engine" inspect --format '{{.State.ExitCode}}' "$name")
[[ $code == 0 ]] || fail "exit status $code after SIGTERM"
((stop_ms < 5000)) || fail "stopping took $stop_ms ms"
# The log goes to a file first: with pipefail, grep -q closing the pipe at its first match would
# fail the pipeline by SIGPIPE to the engine whenever the match came before the log's end.
"$engine" logs "$name" >"$work/server.log" 2>&1 || fail "cannot read the container's log"
grep -q "draining signal=SIGTERM" "$work/server.log" || fail "no draining line in the server's log"
echo "container test: stopped by SIGTERM in $stop_ms ms with exit status 0"

# The Kubernetes manifests from the same image, played by podman (it prints its own failure).
if [[ $engine == podman ]]; then
  tests/container/kube_play_test.sh "$image" "$build" || { echo "container test: FAILED: the kube play test" >&2; exit 1; }
else
  echo "container test: NOT RUN: the kube play test needs podman, and the image is in $engine's store"
fi
echo "container test: passed"
