#!/usr/bin/env bash
# The Kubernetes manifests run for real (issue 15 item 15): `podman kube play` on a copy of
# deploy/kubernetes's Deployment and Service (tests/container/kube_render.py changes only the image,
# the name, the replica count and the host ports, and says so), then: the pod runs and answers
# health through its published port, the bundled batch through it equals a host server's, and what
# podman applies of the manifest is checked in the running container (the user, args and
# environment, the JSON log, the CPU and memory limits and the memory request, a read-only root,
# no capabilities, no privilege escalation, seccomp, the pod's labels, SIGTERM's drain). For each
# field podman cannot do it prints one line "kube play: not supported by podman X.Y: FIELD ..."
# with what showed it; tests/deploy/test_manifests.py checks those fields statically. Everything it
# played is torn down in a trap, on failure too, after printing the pod's log. Needs podman (as
# root: scripts/container-engine has installed catatonit, which podman builds the pods' pause image from).
# Never skips; exit 1 on any failure.
#   tests/container/kube_play_test.sh IMAGE BUILD_DIR   (IMAGE: in podman's store, e.g. grasp-server:test)
# shellcheck disable=SC2154  # the manifest's figures are variables set by kube_render.py's output
set -euo pipefail
cd "$(dirname "$0")/../.."
image=${1:?usage: kube_play_test.sh IMAGE BUILD_DIR}
build=${2:?usage: kube_play_test.sh IMAGE BUILD_DIR}
client=$build/client/cpp/grasp-client
server=$build/server/grasp-server
work=$(mktemp -d)
name=grasp-kube-test-$$
root_name=grasp-kube-root-$$
host_server=
played=()     # the rendered files given to kube play, torn down by the trap
started=$(date +%s%N)

say() { echo "kube play test: $*"; }
cleanup() {
  [[ -n $host_server ]] && kill -TERM "$host_server" 2>/dev/null && wait "$host_server" 2>/dev/null || true
  local file
  for file in "${played[@]}"; do
    timeout 60 podman kube down "$file" >/dev/null 2>&1 || true
  done
  # kube down finds the pods by the Deployment's name; whatever it left is removed by name.
  local pod
  for pod in $(podman pod ps -q --filter "name=^($name|$root_name)-pod-" 2>/dev/null); do
    podman pod rm -f "$pod" >/dev/null 2>&1 || true
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap "exit 1" INT TERM   # the trap above then runs too
fail() {
  echo "kube play test: FAILED: $*" >&2
  [[ -s $work/play.log ]] && { echo "--- podman kube play:" >&2; tail -n 20 "$work/play.log" >&2; }
  if [[ -n ${container:-} ]] && podman container exists "$container" 2>/dev/null; then
    echo "--- podman pod ps; podman logs $container:" >&2
    podman pod ps --filter "name=^$name-pod-" >&2 || true
    podman logs "$container" 2>&1 | tail -n 30 >&2 || true
  fi
  exit 1
}
free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
# One line per field podman ignores or cannot do: FIELD, what showed it, and where it is checked.
unsupported() {
  echo "kube play: not supported by podman $version: $1 (${3:-checked statically by tests/deploy}): $2"
}
# `podman inspect` of the container, one Go template.
field() { podman inspect --format "$1" "$container"; }

command -v podman >/dev/null || fail "podman is not installed (scripts/container-engine installs it)"
version=$(podman version --format '{{.Client.Version}}')
version=${version%.*}
[[ -x $client && -x $server ]] || fail "no grasp-client or grasp-server in $build"
podman image exists "$image" || fail "podman has no image $image (scripts/container-image builds it)"
# podman builds its pause image (the pod's infra container) from catatonit, which Debian's podman
# only recommends (scripts/container-engine installs it); without it every kube play fails.
command -v catatonit >/dev/null || [[ -x /usr/libexec/podman/catatonit ]] \
  || fail "catatonit is missing: scripts/container-engine installs it (as root)"

grpc_port=$(free_port)
metrics_port=$(free_port)
while [[ $metrics_port == "$grpc_port" ]]; do metrics_port=$(free_port); done
http_port=$(free_port)
while [[ $http_port == "$grpc_port" || $http_port == "$metrics_port" ]]; do http_port=$(free_port); done
/usr/bin/python3 tests/container/kube_render.py deploy/kubernetes "$image" "$name" \
  "$grpc_port" "$metrics_port" "$http_port" "$work/kube.yaml" >"$work/expected.sh" || fail "cannot render the manifests"
sed -n 's/^# /kube play test: /p' "$work/expected.sh"
# shellcheck source=/dev/null
source "$work/expected.sh"
pod=$name-pod-0                          # podman 4.3 names a Deployment's pods NAME-pod-INDEX
container=$pod-$container_name

# --build=false: never build an image from a directory named like it; --log-level info: podman
# says there which kinds it does not play.
played+=("$work/kube.yaml")
timeout 120 podman --log-level info kube play --build=false "$work/kube.yaml" >"$work/play.log" 2>&1 \
  || fail "podman kube play failed"
podman container exists "$container" || fail "kube play made no container $container"
say "played the Deployment and Service with podman $version: pod $pod, gRPC on 127.0.0.1:$grpc_port, metrics on 127.0.0.1:$metrics_port"

# Ready: the container runs and health answers SERVING through the published port, within the
# startup probe's budget (periodSeconds x failureThreshold).
wait_start=$(date +%s%N)
deadline=$(( $(date +%s) + startup_budget_s ))
until "$client" health --address "127.0.0.1:$grpc_port" --retries 1 --deadline 1 >/dev/null 2>&1; do
  [[ $(field '{{.State.Status}}') == running ]] || fail "the container is $(field '{{.State.Status}}'), not running"
  (( $(date +%s) < deadline )) || fail "no SERVING through 127.0.0.1:$grpc_port within the startup probe's ${startup_budget_s} s"
  sleep 0.2
done
say "pod running, SERVING through the published port $(( ($(date +%s%N) - wait_start) / 1000000 )) ms after kube play returned"

# The probes: podman 4.3 makes a health check of a livenessProbe's exec command (tried), none of
# a gRPC one, and has no startup or readiness checks. The Check calls the probes would make are
# made here from the host instead, with their timeouts.
if [[ -z $(field '{{if .Config.Healthcheck}}{{.Config.Healthcheck.Test}}{{end}}') ]]; then
  unsupported "startupProbe.grpc" "podman 4.3 has no startup checks; the test waited for SERVING itself, within the probe's $startup_budget_s s"
  unsupported "readinessProbe.grpc" "podman has no readiness (no endpoints to leave); the test makes its Check (${readiness_service:-the server}) from the host"
  unsupported "livenessProbe.grpc" "the container got no health check from it (an exec probe would give one); the test makes its Check from the host"
else
  podman healthcheck run "$container" >/dev/null || fail "the health check podman made of the probes fails"
  say "podman made a health check of the probes, and it passes"
fi
"$client" health --address "127.0.0.1:$grpc_port" --retries 1 --deadline "$readiness_timeout_s" \
  --service "$readiness_service" >/dev/null || fail "readiness (service $readiness_service) is not SERVING"
"$client" health --address "127.0.0.1:$grpc_port" --retries 1 --deadline "$liveness_timeout_s" \
  ${liveness_service:+--service "$liveness_service"} >/dev/null || fail "liveness is not SERVING"
say "the probes' targets answer SERVING from the host: readiness (${readiness_service:-the server}), liveness and startup (${liveness_service:-the server}) on port $probe_port"
if grep -q "Kube kind Service not supported" "$work/play.log"; then
  unsupported "kind Service (clusterIP: $service_cluster_ip)" \
    "podman says \"Kube kind Service not supported\"; no DNS name, the pod is reached through its hostPort"
else
  say "podman played the Service (no further check)"
fi

# The bundled batch through the pod, against a server outside the container.
"$client" evaluate data/example-batch.json --json --address "127.0.0.1:$grpc_port" >"$work/pod.json" \
  || fail "the batch through the pod failed"
host_port=$(free_port)
"$server" --address "127.0.0.1:$host_port" --metrics-address "" --http-address "" --log-level warn 2>"$work/host.log" &
host_server=$!
for _ in $(seq 100); do
  "$client" health --address "127.0.0.1:$host_port" --retries 1 >/dev/null 2>&1 && break
  kill -0 "$host_server" 2>/dev/null || { cat "$work/host.log" >&2; fail "the host server exited"; }
  sleep 0.1
done
"$client" evaluate data/example-batch.json --json --address "127.0.0.1:$host_port" >"$work/host.json" \
  || fail "the batch through the host server failed"
/usr/bin/python3 tests/container/compare_results.py "$work/pod.json" "$work/host.json" \
  || fail "the pod's results differ from the host's"
kill -TERM "$host_server"; wait "$host_server" || true
host_server=

# What podman applies of the manifest, seen from inside the running container.
[[ $(podman exec "$container" id -u):$(podman exec "$container" id -g) == "$run_as_user:$run_as_group" ]] \
  || fail "runs as $(podman exec "$container" id), not $run_as_user:$run_as_group"
[[ $(podman exec "$container" printenv GRASP_THREADS) == "$threads" ]] || fail "GRASP_THREADS is not $threads"
[[ $(field '{{join .Args " "}}') == "$args" ]] || fail "the args are $(field '{{join .Args " "}}'), not $args"
podman logs "$container" >"$work/server.log" 2>&1 || fail "cannot read the container's log"
/usr/bin/python3 - "$work/server.log" "$address" "$metrics_address" "$threads" <<'EOF' || fail "the log does not show the manifest's args and environment"
import json, sys
lines = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]  # every line JSON
(listening,) = [line for line in lines if line.get("event") == "listening"]
assert listening["address"] == sys.argv[2], listening
assert listening["metrics"] == sys.argv[3], listening
assert listening["threads"] == int(sys.argv[4]), listening
EOF
say "uid $run_as_user gid $run_as_group (runAsUser, runAsGroup), args \"$args\", GRASP_THREADS=$threads, every log line JSON (--log-format $log_format)"
# (read whole before it is matched: with pipefail, grep -q leaving early fails a curl still writing)
metrics=$(curl -sf -m 5 "http://127.0.0.1:$metrics_port/metrics") || fail "no metrics through the published metrics port"
[[ $'\n'$metrics == *$'\n# TYPE '* ]] || fail "no Prometheus metrics through the published metrics port"
# The Service's http port: the JSON API answers the bundled batch as the gRPC port did.
curl -sf -m 60 -X POST "http://127.0.0.1:$http_port/v1/grasp:evaluate" -H "Content-Type: application/json" \
  --data-binary @data/example-batch.json >"$work/pod-http.json" || fail "the JSON API through the published http port failed"
/usr/bin/python3 tests/container/compare_results.py "$work/pod-http.json" "$work/pod.json" \
  || fail "the JSON API's results differ from the gRPC port's"
say "the HTTP/JSON API on the Service's http port answers the batch as the gRPC port does"

cgroup_memory=$(podman exec "$container" sh -c \
  'cat /sys/fs/cgroup/memory.max 2>/dev/null || cat /sys/fs/cgroup/memory/memory.limit_in_bytes')
[[ $(field '{{.HostConfig.Memory}}') == "$memory_limit_bytes" && $cgroup_memory == "$memory_limit_bytes" ]] \
  || fail "memory limit: podman $(field '{{.HostConfig.Memory}}'), cgroup $cgroup_memory, not $memory_limit_bytes"
[[ $(field '{{.HostConfig.MemoryReservation}}') == "$memory_request_bytes" ]] \
  || fail "memory request: reservation $(field '{{.HostConfig.MemoryReservation}}'), not $memory_request_bytes"
cpus=$(/usr/bin/python3 -c "print($(field '{{.HostConfig.CpuQuota}}') / $(field '{{.HostConfig.CpuPeriod}}'))")
/usr/bin/python3 -c "import sys; sys.exit(abs($cpus - $cpu_limit) > 1e-9)" || fail "CPU limit $cpus, not $cpu_limit"
say "limits.memory $memory_limit_bytes bytes (the container's cgroup), requests.memory $memory_request_bytes (reservation), limits.cpu $cpus (CFS quota)"
shares=$(field '{{.HostConfig.CpuShares}}')
if [[ $shares == "$cpu_request_shares" ]]; then
  say "requests.cpu $cpu_request: cpu shares $shares"
else
  [[ $shares == 0 ]] && shares="unset (the cgroup's default 1024)"
  unsupported "resources.requests.cpu" "cpu shares $shares, not the $cpu_request_shares Kubernetes gives $cpu_request CPU" \
    "not checked by tests/deploy"
fi

podman exec "$container" sh -c 'touch /kube-play-test' 2>/dev/null && fail "the root file system is writable"
status=$(podman exec "$container" cat /proc/1/status)
if ! grep -q '^CapEff:[[:space:]]*0*$' <<<"$status" || ! grep -q '^CapBnd:[[:space:]]*0*$' <<<"$status"; then
  fail "capabilities left: $(grep ^Cap <<<"$status" | tr '\n' ' ')"
fi
grep -q '^NoNewPrivs:[[:space:]]*1$' <<<"$status" || fail "privilege escalation is allowed (NoNewPrivs 0)"
grep -q '^Seccomp:[[:space:]]*2$' <<<"$status" || fail "no seccomp filter (RuntimeDefault)"
[[ $(podman pod inspect --format "{{index .Labels \"${label%%=*}\"}}" "$pod") == "${label#*=}" ]] \
  || fail "the pod has no label $label (the Service's selector)"
say "read-only root, no capabilities (drop ALL), no new privileges, a seccomp filter (RuntimeDefault), the pod labelled $label"

# runAsNonRoot: the kubelet refuses to start a container that would run as uid 0. A copy of the
# Deployment with runAsUser 0 (and no ports) shows whether podman does.
/usr/bin/python3 tests/container/kube_render.py deploy/kubernetes "$image" "$root_name" 0 0 0 \
  "$work/root.yaml" --root-variant >/dev/null || fail "cannot render the root variant"
played+=("$work/root.yaml")
if timeout 120 podman kube play --build=false "$work/root.yaml" >"$work/root.log" 2>&1; then
  root_uid=$(podman exec "$root_name-pod-0-$container_name" id -u 2>/dev/null || echo "none (not running)")
  [[ $root_uid == 0 ]] || fail "the runAsUser 0 copy was started but runs as uid $root_uid"
  unsupported "securityContext.runAsNonRoot" "a copy with runAsUser 0 ran, as uid 0"
else
  say "runAsNonRoot: podman refused the runAsUser 0 copy: $(tail -n 1 "$work/root.log")"
fi
timeout 60 podman kube down "$work/root.yaml" >/dev/null 2>&1 || fail "cannot tear down the root variant"

# Stop: podman stops with its own timeout (terminationGracePeriodSeconds becomes it only if
# podman reads it), so the test gives the manifest's explicitly. In Kubernetes preStop's sleep
# runs before SIGTERM; the delay from the stop to the server's draining line shows whether it ran.
stop_timeout=$(field '{{.Config.StopTimeout}}')
if [[ $stop_timeout == "$termination_grace_s" ]]; then
  say "terminationGracePeriodSeconds $termination_grace_s: podman's stop timeout"
else
  unsupported "terminationGracePeriodSeconds" "the container's stop timeout is podman's ${stop_timeout} s, not $termination_grace_s; the test stops it with -t $termination_grace_s"
fi
stop_start=$(date +%s.%N)
timeout 90 podman stop -t "$termination_grace_s" "$container" >/dev/null 2>>"$work/play.log" || fail "podman stop failed"
stop_s=$(/usr/bin/python3 -c "import time; print(f'{time.time() - $stop_start:.2f}')")
code=$(field '{{.State.ExitCode}}')
[[ $code == 0 ]] || fail "exit status $code after SIGTERM"
podman logs "$container" >"$work/server.log" 2>&1 || fail "cannot read the container's log"
sigterm_s=$(/usr/bin/python3 - "$work/server.log" "$stop_start" "$grace_period_s" <<'EOF'
import datetime, json, sys
lines = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
(draining,) = [line for line in lines if line.get("event") == "draining"]
assert draining["signal"] == "SIGTERM" and draining["grace_period_s"] == float(sys.argv[3]), draining
assert any(line.get("event") == "stopped" for line in lines)
at = datetime.datetime.strptime(draining["time"], "%Y-%m-%dT%H:%M:%S.%fZ").replace(tzinfo=datetime.timezone.utc)
print(f"{at.timestamp() - float(sys.argv[2]):.2f}")
EOF
) || fail "no drain on SIGTERM with --grace-period $grace_period_s in the log"
if /usr/bin/python3 -c "import sys; sys.exit($sigterm_s < $pre_stop_sleep_s)"; then
  say "lifecycle.preStop ($pre_stop): SIGTERM came $sigterm_s s after the stop, after it"
else
  unsupported "lifecycle.preStop ($pre_stop)" "SIGTERM reached the server $sigterm_s s after the stop, not after the sleep"
fi
say "stopped in $stop_s s: drained on SIGTERM (grace period $grace_period_s s, from --grace-period), exit status 0"
unsupported "spec.strategy ($strategy)" "podman has no rollout; kube play --replace tears the old pods down before making the new" \
  "not exercised: podman's man page"

timeout 60 podman kube down "$work/kube.yaml" >/dev/null 2>>"$work/play.log" || fail "podman kube down failed"
played=()
podman pod exists "$pod" && fail "the pod $pod is still there after kube down"
say "torn down with podman kube down"
say "passed in $(( ($(date +%s%N) - started) / 1000000000 )) s"
