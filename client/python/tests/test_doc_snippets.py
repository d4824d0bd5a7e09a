"""Every code block of README.md and docs/*.md runs, so that no example can rot.

A fenced block runs unless the line just before its fence is a marker
    <!-- doc-test: skip (why) -->
which must say why (the block installs packages, builds, serves in the foreground, or needs
certificates, containers or remote servers): a skip without a reason fails. Python blocks run under
this interpreter, shell blocks (sh, bash or no language) under `bash -e`, each in a scratch folder
that looks like a clone (client/, data/, docs/, proto/ and scripts/ linked, build/release pointing at
the build under test), against a grasp-server started by the test: the documented default address
127.0.0.1:50051 is replaced by that server's, GRASP_ADDRESS names it, and grasp-server and
grasp-client are on PATH. A block fails the test when it exits non-zero.
"""
import os
import pathlib
import re
import subprocess
import sys

import pytest

from conftest import ROOT, SERVER_BIN, Server

DOCUMENTS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
SKIP = re.compile(r"^<!-- doc-test: skip(?: \((?P<why>[^)]*)\))? -->$")
SHELLS = {"", "sh", "bash", "shell"}
DEFAULT_ADDRESS = "127.0.0.1:50051"


def blocks(path):
    """(language, first line number, code, skip reason or None) of each fenced block of `path`."""
    found = []
    lines = path.read_text(encoding="utf-8").split("\n")
    i = 0
    while i < len(lines):
        fence = re.match(r"^```(\w*)\s*$", lines[i])
        if not fence:
            i += 1
            continue
        start = i
        marker = SKIP.match(lines[i - 1].strip()) if i > 0 else None
        i += 1
        body = []
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        reason = None if marker is None else (marker.group("why") or "")
        found.append((fence.group(1), start + 1, "\n".join(body) + "\n", reason))
        i += 1
    return found


ALL_BLOCKS = [(doc, *b) for doc in DOCUMENTS for b in blocks(doc)]
# Languages of the analysis tools the HTTP/JSON API serves, with no interpreter on this machine.
FOREIGN = ("matlab", "r")
RUNNABLE = [b for b in ALL_BLOCKS if b[4] is None and (b[1] in SHELLS or b[1] == "python")]


def block_id(block):
    return f"{block[0].relative_to(ROOT)}:{block[2]}"


def test_every_block_is_run_or_skipped_with_a_reason():
    assert RUNNABLE, "no runnable block found: the extraction is broken"
    for doc, language, line, _, reason in ALL_BLOCKS:
        assert reason is None or reason.strip(), f"{doc.relative_to(ROOT)}:{line}: a skip must say why"
        assert language in SHELLS or language in ("python", "json", "text", "proto", "yaml") + FOREIGN, \
            f"{doc.relative_to(ROOT)}:{line}: unknown block language {language!r}"
        # MATLAB and R have no interpreter here: their examples must say they are not run.
        assert language not in FOREIGN or reason, f"{doc.relative_to(ROOT)}:{line}: a {language} block needs a skip"
    # The README's own examples of both clients are among those run.
    readme = [b for b in RUNNABLE if b[0].name == "README.md"]
    assert any(b[1] == "python" and "predict" in b[3] for b in readme)
    assert any("grasp-client evaluate" in b[3] for b in readme)


@pytest.fixture(scope="module")
def clone_like(tmp_path_factory, shared_server):
    """A scratch folder that looks like a built clone, and the environment the blocks run in."""
    scratch = tmp_path_factory.mktemp("doc-snippets")
    for name in ("client", "data", "docs", "proto", "scripts"):
        (scratch / name).symlink_to(ROOT / name)
    build = pathlib.Path(SERVER_BIN).resolve().parent.parent  # .../build/<preset>
    (scratch / "build").mkdir()
    (scratch / "build" / "release").symlink_to(build)
    env = dict(os.environ, GRASP_ADDRESS=shared_server.address,
               PATH=os.pathsep.join([str(build / "server"), str(build / "client" / "cpp"), os.environ["PATH"]]),
               PYTHONDONTWRITEBYTECODE="1")
    return scratch, env, shared_server.address


@pytest.mark.parametrize("block", RUNNABLE, ids=block_id)
def test_block_runs(block, clone_like):
    doc, language, line, code, _ = block
    scratch, env, address = clone_like
    code = code.replace(DEFAULT_ADDRESS, address)
    command = [sys.executable, "-c", code] if language == "python" else ["bash", "-e", "-c", code]
    run = subprocess.run(command, cwd=scratch, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, (f"{doc.relative_to(ROOT)}:{line} exited {run.returncode}\n--- code\n{code}"
                                 f"--- stdout\n{run.stdout[-3000:]}\n--- stderr\n{run.stderr[-3000:]}")
