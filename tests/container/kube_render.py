"""Renders deploy/kubernetes's Deployment and Service for `podman kube play` (tests/container/
kube_play_test.sh) and prints, as shell assignments, what the manifests promise, for the test to
check against the running pod.

The manifests are used as they are, but for what one host running podman needs, each printed as a
comment line ("# changed in the copy: ..."):
  - the image: IMAGE, the one scripts/container-image built, instead of the registry name;
  - the Deployment's name: NAME, so that parallel runs make pods of their own names;
  - spec.replicas: 1. podman 4.3 makes a pod per replica on this one host, and each would publish
    the same host ports (the second fails "address already in use");
  - hostPort and hostIP on each port: free loopback ports. podman 4.3 publishes a containerPort
    without hostPort on the same port of every host interface, which parallel runs (or anything on
    50051) would clash over, and the Service, which would give clients the pod's address, is not
    played by podman.
With --root-variant the copy is the Deployment alone, run as uid 0 with no ports: the test plays it to see whether
podman enforces runAsNonRoot, as the kubelet does by refusing to start such a container.

  kube_render.py MANIFEST_DIR IMAGE NAME GRPC_HOST_PORT METRICS_HOST_PORT HTTP_HOST_PORT OUT.yaml [--root-variant]
"""
import re
import shlex
import sys

import yaml


def quantity(text):
    """A Kubernetes quantity as a number: 512Mi -> 536870912, 500m -> 0.5, 2 -> 2."""
    match = re.fullmatch(r"([0-9.]+)(m|k|M|G|Ki|Mi|Gi)?", str(text))
    if not match:
        raise ValueError(f"not a quantity this test knows: {text!r}")
    scale = {None: 1, "m": 1e-3, "k": 1e3, "M": 1e6, "G": 1e9, "Ki": 2**10, "Mi": 2**20, "Gi": 2**30}
    value = float(match.group(1)) * scale[match.group(2)]
    return int(value) if value == int(value) else value


def main(argv):
    manifests, image, name, grpc_port, metrics_port, http_port, out = argv[:7]
    root_variant = "--root-variant" in argv[7:]
    with open(f"{manifests}/deployment.yaml") as f:
        deployment = yaml.safe_load(f)
    with open(f"{manifests}/service.yaml") as f:
        service = yaml.safe_load(f)
    assert deployment["kind"] == "Deployment" and service["kind"] == "Service"

    pod = deployment["spec"]["template"]["spec"]
    (container,) = pod["containers"]
    expected = {
        "replicas": deployment["spec"]["replicas"],
        "container_name": container["name"],
        "run_as_user": pod["securityContext"]["runAsUser"],
        "run_as_group": pod["securityContext"]["runAsGroup"],
        "termination_grace_s": pod["terminationGracePeriodSeconds"],
        "pre_stop": " ".join(container["lifecycle"]["preStop"]["exec"]["command"]),
        "pre_stop_sleep_s": container["lifecycle"]["preStop"]["exec"]["command"][1],
        "args": " ".join(container["args"]),
        "grace_period_s": container["args"][container["args"].index("--grace-period") + 1],
        "address": container["args"][container["args"].index("--address") + 1],
        "metrics_address": container["args"][container["args"].index("--metrics-address") + 1],
        "log_format": container["args"][container["args"].index("--log-format") + 1],
        "threads": {e["name"]: e["value"] for e in container["env"]}["GRASP_THREADS"],
        "memory_limit_bytes": quantity(container["resources"]["limits"]["memory"]),
        "memory_request_bytes": quantity(container["resources"]["requests"]["memory"]),
        "cpu_limit": quantity(container["resources"]["limits"]["cpu"]),
        "cpu_request": quantity(container["resources"]["requests"]["cpu"]),
        # Kubernetes's cgroup v1 cpu.shares for the request: 1024 per CPU.
        "cpu_request_shares": int(quantity(container["resources"]["requests"]["cpu"]) * 1024),
        "startup_budget_s": container["startupProbe"]["periodSeconds"]
                            * container["startupProbe"]["failureThreshold"],
        "readiness_service": container["readinessProbe"]["grpc"].get("service", ""),
        "readiness_timeout_s": container["readinessProbe"]["timeoutSeconds"],
        "liveness_service": container["livenessProbe"]["grpc"].get("service", ""),
        "liveness_timeout_s": container["livenessProbe"]["timeoutSeconds"],
        "probe_port": container["livenessProbe"]["grpc"]["port"],
        "strategy": deployment["spec"]["strategy"]["type"],
        "label": "{}={}".format(*next(iter(service["spec"]["selector"].items()))),
        "service_cluster_ip": service["spec"].get("clusterIP", ""),
    }
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        assert "grpc" in container[probe], f"{probe} is no longer a gRPC probe: the test needs updating"

    changes = [f"image {container['image']} -> {image}",
               f"metadata.name {deployment['metadata']['name']} -> {name}",
               f"spec.replicas {deployment['spec']['replicas']} -> 1 (a pod per replica on one host, "
               "each publishing the same host ports)"]
    container["image"] = image
    deployment["metadata"]["name"] = name
    deployment["spec"]["replicas"] = 1
    if root_variant:
        pod["securityContext"]["runAsUser"] = 0
        del container["ports"]
    else:
        host_ports = {"grpc": int(grpc_port), "metrics": int(metrics_port), "http": int(http_port)}
        for port in container["ports"]:
            port["hostPort"] = host_ports[port["name"]]
            port["hostIP"] = "127.0.0.1"
            changes.append(f"ports.{port['name']}: hostPort {port['hostPort']} on 127.0.0.1 "
                           f"for containerPort {port['containerPort']}")
    with open(out, "w") as f:
        yaml.safe_dump_all([deployment] if root_variant else [deployment, service], f, sort_keys=False)
    if not root_variant:
        for change in changes:
            print(f"# changed in the copy: {change}")
    for key, value in expected.items():
        print(f"{key}={shlex.quote(str(value))}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 8:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1:]))
