"""deploy/ against the Dockerfile and the server itself: every manifest parses, and ports, probes,
timings, flags, users and image names agree with what grasp-server and the image actually do."""
import json
import os
import pathlib
import re
import subprocess

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEPLOY = ROOT / "deploy"
SERVER_BIN = os.environ.get("GRASP_SERVER_BIN", str(ROOT / "build" / "dev" / "server" / "grasp-server"))


def load_all(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d is not None]


@pytest.fixture(scope="module")
def k8s():
    docs = {}
    for path in sorted((DEPLOY / "kubernetes").glob("*.yaml")):
        for doc in load_all(path):
            docs[doc["kind"]] = doc
    return docs


@pytest.fixture(scope="module")
def dockerfile():
    text = (ROOT / "Dockerfile").read_text()
    runtime = text[text.rindex("\nFROM "):]  # the last stage is the image
    return {
        "expose": [int(p) for line in re.findall(r"^EXPOSE (.+)$", runtime, re.M) for p in line.split()],
        "user": re.search(r"^USER (\d+)(?::(\d+))?", runtime, re.M).groups(),
        "env": dict(re.findall(r"(GRASP_[A-Z_]+)=(\S+)", runtime)),
        "healthcheck": re.search(r"^HEALTHCHECK .*?CMD (\[.*?\])", runtime, re.M | re.S).group(1),
        "entrypoint": re.search(r"^ENTRYPOINT (\[.*\])", runtime, re.M).group(1),
    }


@pytest.fixture(scope="module")
def server_flags():
    """flag -> (environment variable, default) from the server's own --help."""
    usage = subprocess.run([SERVER_BIN, "--help"], check=True, capture_output=True, text=True).stdout
    flags = {}
    for match in re.finditer(r"^  --([a-z-]+) \((GRASP_[A-Z_]+)\)\n((?:      .*\n)+)", usage, re.M):
        default = re.search(r"\(default ([^)]*)\)", match.group(3))
        flags[match.group(1)] = (match.group(2), default.group(1) if default else None)
    assert {"address", "grace-period", "shutdown-delay", "threads", "metrics-address", "http-address"} <= flags.keys()
    return flags


def port_of(address):
    return int(address.rsplit(":", 1)[1])


def container_settings(container, dockerfile, server_flags):
    """The server's effective settings in a container: defaults, then the image's ENV, then the
    container's env, then its args (flags win, as in the server)."""
    settings = {flag: default for flag, (_, default) in server_flags.items()}
    by_env = {env: flag for flag, (env, _) in server_flags.items()}
    for env, value in dockerfile["env"].items():
        settings[by_env[env]] = value
    for item in container.get("env", []):
        assert item["name"] in by_env, f"unknown environment variable {item['name']}"
        settings[by_env[item["name"]]] = item["value"]
    args = container.get("args", [])
    for i in range(0, len(args), 2):
        flag = args[i]
        assert flag.startswith("--") and flag[2:] in server_flags, f"grasp-server has no flag {flag}"
        settings[flag[2:]] = args[i + 1]
    return settings


def test_dockerfile_serves_on_all_interfaces_as_non_root(dockerfile, server_flags):
    assert port_of(dockerfile["env"]["GRASP_ADDRESS"]) in dockerfile["expose"]
    assert dockerfile["env"]["GRASP_ADDRESS"].startswith("0.0.0.0:")
    assert port_of(dockerfile["env"]["GRASP_METRICS_ADDRESS"]) in dockerfile["expose"]
    assert dockerfile["env"]["GRASP_HTTP_ADDRESS"].startswith("0.0.0.0:")
    assert port_of(dockerfile["env"]["GRASP_HTTP_ADDRESS"]) in dockerfile["expose"]
    assert int(dockerfile["user"][0]) != 0
    assert "grasp-client" in dockerfile["healthcheck"] and "health" in dockerfile["healthcheck"]
    check = json.loads(dockerfile["healthcheck"])
    assert port_of(check[check.index("--address") + 1]) == port_of(dockerfile["env"]["GRASP_ADDRESS"])
    assert "grasp-server" in dockerfile["entrypoint"]
    assert server_flags["address"][1].startswith("127.0.0.1:"), "the binary's own default stays loopback"
    assert server_flags["http-address"][1].startswith("127.0.0.1:"), "the binary's own default stays loopback"


def test_every_manifest_parses_with_the_expected_kinds(k8s):
    assert {"Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget",
            "Kustomization"} <= k8s.keys()
    listed = set(k8s["Kustomization"]["resources"])
    on_disk = {p.name for p in (DEPLOY / "kubernetes").glob("*.yaml")} - {"kustomization.yaml"}
    assert listed == on_disk


def test_deployment_ports_and_probes_agree_with_the_server(k8s, dockerfile, server_flags):
    deployment = k8s["Deployment"]
    pod = deployment["spec"]["template"]["spec"]
    (container,) = pod["containers"]
    settings = container_settings(container, dockerfile, server_flags)
    ports = {p["name"]: p["containerPort"] for p in container["ports"]}
    assert ports["grpc"] == port_of(settings["address"])
    assert ports["metrics"] == port_of(settings["metrics-address"])
    assert ports["http"] == port_of(settings["http-address"])
    assert settings["address"].startswith("0.0.0.0:") and settings["http-address"].startswith("0.0.0.0:")
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        grpc_probe = container[probe]["grpc"]
        assert grpc_probe["port"] == ports["grpc"], probe
        # The services the server's health registers: the whole server ("") and grasp.v1's.
        assert grpc_probe.get("service", "") in ("", "grasp.v1.GraspService"), probe
        assert container[probe].get("timeoutSeconds", 1) < container[probe].get("periodSeconds", 10), probe
    # Threads: the CPU limit, not the node's cores.
    assert int(settings["threads"]) == int(float(container["resources"]["limits"]["cpu"]))
    assert container["resources"]["requests"]["memory"] and container["resources"]["limits"]["memory"]


def test_termination_grace_covers_prestop_delay_and_drain(k8s, dockerfile, server_flags):
    pod = k8s["Deployment"]["spec"]["template"]["spec"]
    (container,) = pod["containers"]
    settings = container_settings(container, dockerfile, server_flags)
    command = container["lifecycle"]["preStop"]["exec"]["command"]
    assert command[0] == "sleep"
    pre_stop = float(command[1])
    drain = float(settings["grace-period"]) + float(settings["shutdown-delay"])
    assert pre_stop >= 1
    assert pod["terminationGracePeriodSeconds"] >= pre_stop + drain + 1


def test_users_and_security_match_the_image(k8s, dockerfile):
    pod = k8s["Deployment"]["spec"]["template"]["spec"]
    assert pod["securityContext"]["runAsNonRoot"] is True
    assert str(pod["securityContext"]["runAsUser"]) == dockerfile["user"][0]
    (container,) = pod["containers"]
    assert container["securityContext"]["allowPrivilegeEscalation"] is False
    assert container["securityContext"]["readOnlyRootFilesystem"] is True


def test_image_names_are_the_ones_the_project_builds(k8s):
    built = re.search(r"tag=\$\{1:-([^}]+)\}", (ROOT / "scripts" / "container-image").read_text()).group(1)
    repository, tag = built.split(":")
    (container,) = k8s["Deployment"]["spec"]["template"]["spec"]["containers"]
    assert container["image"] == repository
    (image,) = k8s["Kustomization"]["images"]
    assert image["name"] == repository and image["newTag"] == tag
    compose = load_all(DEPLOY / "compose.yaml")[0]
    assert compose["services"]["grasp-server"]["image"] == built


def test_service_is_headless_and_selects_the_pods(k8s):
    labels = k8s["Deployment"]["spec"]["template"]["metadata"]["labels"]
    service = k8s["Service"]["spec"]
    assert service["clusterIP"] == "None"
    assert service["selector"].items() <= labels.items()
    (container,) = k8s["Deployment"]["spec"]["template"]["spec"]["containers"]
    names = {p["name"] for p in container["ports"]}
    assert {p["targetPort"] for p in service["ports"]} == names, "every port of the pod is the Service's"
    assert k8s["Deployment"]["spec"]["selector"]["matchLabels"].items() <= labels.items()


def test_autoscaler_and_disruption_budget_fit_the_deployment(k8s):
    deployment = k8s["Deployment"]
    hpa = k8s["HorizontalPodAutoscaler"]["spec"]
    assert hpa["scaleTargetRef"]["kind"] == "Deployment"
    assert hpa["scaleTargetRef"]["name"] == deployment["metadata"]["name"]
    assert hpa["minReplicas"] <= deployment["spec"]["replicas"] <= hpa["maxReplicas"]
    pdb = k8s["PodDisruptionBudget"]["spec"]
    labels = deployment["spec"]["template"]["metadata"]["labels"]
    assert pdb["selector"]["matchLabels"].items() <= labels.items()
    # A budget as large as the smallest replica count would block every node drain.
    assert pdb["minAvailable"] < hpa["minReplicas"]


def test_compose_agrees_with_the_image_and_the_server(dockerfile, server_flags):
    service = load_all(DEPLOY / "compose.yaml")[0]["services"]["grasp-server"]
    env = service["environment"]
    grace = float(env.get("GRASP_GRACE_PERIOD_S", server_flags["grace-period"][1]))
    assert float(service["stop_grace_period"].rstrip("s")) >= grace + 1
    published = {int(p.split(":")[-1]) for p in service["ports"]}
    assert published == set(dockerfile["expose"])
    assert all(p.startswith("127.0.0.1:") for p in service["ports"]), "publish on loopback by default"
    assert service["healthcheck"]["test"][1:3] == ["grasp-client", "health"]
    assert int(env["GRASP_THREADS"]) == int(float(service["deploy"]["resources"]["limits"]["cpus"]))
    assert set(env) <= {e for e, _ in server_flags.values()}
