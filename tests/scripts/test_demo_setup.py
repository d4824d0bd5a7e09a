"""README's first command (scripts/demo) installs and builds only what the server and the C++ client
need; the tests keep everything they had. Its time from a bare container is measured by hand (see
README.md); this checks what makes it short, and that nothing the full run installed was lost."""
import json
import pathlib
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]

# What scripts/install-deps installed before the demo got its own set (commit 8d2b00f): the full run
# must still install all of it.
FULL_BEFORE = """build-essential cmake pkg-config git ccache libeigen3-dev libnlopt-cxx-dev libnlopt-dev
libgtest-dev libgmock-dev libbenchmark-dev clang libclang-rt-14-dev libgrpc++-dev libprotobuf-dev
protobuf-compiler protobuf-compiler-grpc libspdlog-dev libfmt-dev prometheus-cpp-dev grpc-proto
python3-grpcio python3-protobuf python3-numpy python3-matplotlib python3-pytest python3-yaml curl
procps openssl""".split()


def packages(*flags):
    out = subprocess.run([str(ROOT / "scripts" / "install-deps"), *flags, "--list"], check=True,
                         capture_output=True, text=True).stdout
    return out.split()


def test_the_demo_installs_a_subset_without_test_tools_and_the_full_run_keeps_everything():
    demo, full = packages("--demo"), packages()
    assert set(FULL_BEFORE) <= set(full)
    assert set(demo) < set(full)
    for unwanted in ("gtest", "gmock", "benchmark", "clang", "python3", "pytest", "git", "ccache"):
        assert not [p for p in demo if unwanted in p], unwanted
    for needed in ("g++", "cmake", "libeigen3-dev", "libnlopt-cxx-dev", "libgrpc++-dev", "protobuf-compiler-grpc",
                   "libspdlog-dev", "prometheus-cpp-dev", "grpc-proto"):
        assert needed in demo


def test_the_demo_preset_builds_the_two_binaries_without_tests_or_benchmarks():
    presets = json.loads((ROOT / "CMakePresets.json").read_text())
    configure = {p["name"]: p for p in presets["configurePresets"]}["demo"]
    build = {p["name"]: p for p in presets["buildPresets"]}["demo"]
    assert configure["cacheVariables"]["GRASP_BUILD_TESTS"] == "OFF"
    assert configure["cacheVariables"]["GRASP_BUILD_BENCHMARKS"] == "OFF"
    assert sorted(build["targets"]) == ["grasp-client", "grasp-server"]
    # README's commands name build/release: the demo builds there.
    assert configure["binaryDir"] == "${sourceDir}/build/release"
    assert "scripts/build demo" in (ROOT / "scripts" / "demo").read_text()
    # The configuration succeeds with GoogleTest and Google Benchmark made unfindable: the demo
    # does not need the test packages it no longer installs.
    with tempfile.TemporaryDirectory() as build_dir:
        options = [f"-D{k}={v}" for k, v in configure["cacheVariables"].items()]
        run = subprocess.run(["cmake", "-S", str(ROOT), "-B", build_dir, *options,
                              "-DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON", "-DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON"],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stdout + run.stderr
        targets = subprocess.run(["cmake", "--build", build_dir, "--target", "help"], check=True,
                                 capture_output=True, text=True).stdout
        assert "grasp-server" in targets and "grasp-client" in targets
        assert "grasp_core_tests" not in targets and "grasp_core_bench" not in targets
