"""The browser viewer (GET / of grasp-server's HTTP port) in a real browser: Debian's chromium,
headless, driven by chromedriver through python3-selenium.

A grasp-server (GRASP_SERVER_BIN, default the dev build) is started on free ports with its gRPC and
HTTP listeners; the numbers the page shows (each in an element with data-field, its path in the
answer, and data-value, the double as received) are compared with the gRPC answer for the same
condition from the Python client. GRASP_VIEWER_SCREENSHOT=PATH saves a screenshot of the page
showing a batch condition (docs/viewer.png is made so).
"""
import json
import math
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "client" / "python"))

from google.protobuf import json_format  # noqa: E402
from grasp_client import GraspClient, GraspError  # noqa: E402
from grasp_client._stubs import grasp_service_pb2 as pb  # noqa: E402
from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import Select, WebDriverWait  # noqa: E402

SERVER_BIN = os.environ.get("GRASP_SERVER_BIN", str(ROOT / "build" / "dev" / "server" / "grasp-server"))
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
EXAMPLE_BATCH = ROOT / "data" / "example-batch.json"
TOLERANCE = 1e-9
DEG = math.pi / 180


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """grasp-server with its gRPC port and its HTTP port (the viewer and the JSON API)."""

    def __init__(self, token=None):
        self.grpc_address = f"127.0.0.1:{free_port()}"
        self.http_address = f"127.0.0.1:{free_port()}"
        self.url = f"http://{self.http_address}/"
        env = {k: v for k, v in os.environ.items() if not k.startswith("GRASP_")}
        if token:
            env["GRASP_AUTH_TOKEN"] = token
        self.process = subprocess.Popen(
            [SERVER_BIN, "--address", self.grpc_address, "--http-address", self.http_address,
             "--metrics-address", "", "--log-level", "warn"], env=env)
        deadline = time.time() + 30
        while not self._ready():
            if self.process.poll() is not None:
                raise RuntimeError(f"grasp-server exited with {self.process.returncode}")
            if time.time() > deadline:
                self.stop()
                raise RuntimeError(f"grasp-server did not answer GET / on {self.http_address} and gRPC health "
                                   f"on {self.grpc_address}")
            time.sleep(0.05)

    def _ready(self):
        try:
            with urllib.request.urlopen(self.url, timeout=2) as response:
                if response.status != 200:
                    return False
            with GraspClient(self.grpc_address, deadline_s=2, max_attempts=1) as c:
                return c.health()
        except (urllib.error.URLError, OSError, GraspError):
            return False

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


@pytest.fixture(scope="module")
def server():
    s = Server()
    yield s
    s.stop()


@pytest.fixture(scope="module")
def client(server):
    with GraspClient(server.grpc_address, deadline_s=30) as c:
        yield c


@pytest.fixture(scope="module")
def browser():
    for path in (CHROMIUM, CHROMEDRIVER):
        assert shutil.which(path), f"{path} is missing: apt-get install chromium chromium-driver"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--use-gl=angle", "--use-angle=swiftshader",
                     "--enable-unsafe-swiftshader", "--window-size=1500,950", "--disable-dev-shm-usage",
                     "--force-device-scale-factor=1"):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()


# ---------------------------------------------------------------------------------------------------
# The page


def severe_logs(driver, allowed=()):
    """The browser log's SEVERE entries (console errors, failed loads) since the last call, less
    those containing every string of one of `allowed`'s tuples."""
    entries = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    return [e for e in entries if not any(all(s in e["message"] for s in a) for a in allowed)]


def status(driver):
    element = driver.find_element(By.ID, "status")
    return element.get_attribute("data-state"), int(element.get_attribute("data-seq"))


def wait_answer(driver, after_seq, timeout=20):
    """Waits until the page shows the answer to a change made after `after_seq`: its state 'ok' or
    'error' (not 'pending'), its number above after_seq. Returns the state."""
    def answered(d):
        state, seq = status(d)
        return state if state in ("ok", "error") and seq > after_seq else False
    return WebDriverWait(driver, timeout, poll_frequency=0.05).until(answered)


def open_page(driver, server):
    driver.get(server.url)
    return wait_answer(driver, 0)


def shown(driver):
    """Every number the page shows from an answer: {data-field: data-value or None}."""
    return driver.execute_script(
        "const out = {};"
        "document.querySelectorAll('[data-field]').forEach((e) => {"
        "  out[e.dataset.field] = e.hasAttribute('data-value') ? e.dataset.value : null; });"
        "return out;")


def resolve(tree, path):
    """tree at a path such as 'fingers[0].forceN.x'; KeyError when absent."""
    node = tree
    for part in path.replace("]", "").replace("[", ".").split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def assert_shown_equal(values, prefix, expected):
    """Every shown field under `prefix` equals `expected` (a proto3-JSON dict with defaults) to
    TOLERANCE; a field shown without a value is absent there. Returns how many were compared."""
    compared = 0
    for field, value in values.items():
        if not field.startswith(prefix + "."):
            continue
        path = field[len(prefix) + 1:]
        try:
            want = resolve(expected, path)
        except (KeyError, IndexError):
            assert value is None, f"{field}: shown {value}, absent from the gRPC answer"
            continue
        assert value is not None, f"{field}: not shown, the gRPC answer has {want}"
        if isinstance(want, bool):
            assert value == ("true" if want else "false"), f"{field}: shown {value}, gRPC {want}"
        else:
            assert abs(float(value) - float(want)) <= TOLERANCE, f"{field}: shown {value}, gRPC {want}"
        compared += 1
    return compared


def as_dict(message):
    return json_format.MessageToDict(message, including_default_value_fields=True)


def set_input(driver, element_id, text):
    element = driver.find_element(By.ID, element_id)
    element.clear()
    element.send_keys(text)


def canvas_pixels(driver):
    """The 3-D view's pixels, sampled: how many distinct colours, and how many pixels of each
    finger's hue (red thumb, blue index, green middle)."""
    return driver.execute_script("""
      const c = document.querySelector('#scene canvas');
      if (!c) return null;
      const t = document.createElement('canvas');
      t.width = c.width; t.height = c.height;
      const g = t.getContext('2d');
      g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, t.width, t.height).data;
      const colours = new Set();
      let red = 0, blue = 0, green = 0, samples = 0;
      for (let i = 0; i < d.length; i += 4 * 3) {
        const r = d[i], gr = d[i + 1], b = d[i + 2];
        colours.add((r << 16) | (gr << 8) | b);
        samples++;
        if (r > 150 && gr < 90 && b < 90) red++;
        if (b > 150 && r < 90 && gr < 150) blue++;
        if (gr > 120 && r < 90 && b < 110) green++;
      }
      return {colours: colours.size, red, blue, green, samples, width: c.width, height: c.height};
    """)


# ---------------------------------------------------------------------------------------------------
# The conditions, built here independently of the page


def contact(x_mm, y_mm, z_mm, angle_deg, mu=1.0):
    a = angle_deg * DEG
    return {"positionM": {"x": x_mm / 1000, "y": y_mm / 1000, "z": z_mm / 1000},
            "normal": {"x": math.cos(a), "y": math.sin(a), "z": 0.0}, "frictionCoefficient": mu}


def default_condition(grip_n=5.0, thumb_y_mm=-35.0):
    """The page's start: the paper's layout, Kh, a 5 N grip force, a 2 N object, minimum torque."""
    return {"contacts": [contact(0, thumb_y_mm, 0, 90), contact(-21, 20, 0, -90), contact(21, 20, 0, -90)],
            "weights": {"preset": "WEIGHT_PRESET_KH"}, "objectWeight": {"weightN": 2.0}, "gripForceN": grip_n,
            "model": "MODEL_MIN_TORQUE"}


def grpc_prediction(client, condition):
    request = json_format.ParseDict({"condition": condition}, pb.PredictGraspRequest())
    return as_dict(client.predict_message(request).prediction)


# ---------------------------------------------------------------------------------------------------
# Tests


def test_page_loads_draws_and_shows_the_grpc_answer(server, client, browser):
    assert open_page(browser, server) == "ok", browser.find_element(By.ID, "error").text
    assert severe_logs(browser) == []
    assert browser.execute_script("return window.graspViewer.webgl()"), "no WebGL context"
    assert not browser.find_element(By.ID, "error").is_displayed()

    pixels = canvas_pixels(browser)
    assert pixels is not None and pixels["width"] > 100 and pixels["height"] > 100
    assert pixels["colours"] > 50, pixels
    for hue in ("red", "blue", "green"):  # each finger's segments, contact and force (the contact alone: < 70)
        assert pixels[hue] > 150, (hue, pixels)

    values = shown(browser)
    expected = grpc_prediction(client, default_condition())
    # per finger: force and internal force (6), normal force, friction margin, angle margin, two holds;
    # stable, grip force, cost, the focus (3)
    assert assert_shown_equal(values, "prediction", expected) >= 3 * 11 + 6
    assert float(values["prediction.gripForceN"]) == pytest.approx(5.0, abs=1e-9)
    text = browser.find_element(By.ID, "thumb-fy").text
    assert text.endswith(" N") and float(text[:-2]) == pytest.approx(expected["fingers"][0]["forceN"]["y"], abs=1e-4)
    assert browser.find_element(By.ID, "thumb-am").text.endswith(" deg")
    assert browser.find_element(By.ID, "cost-out").text.endswith(" N m")


def test_changing_the_grip_force_updates_the_numbers(server, client, browser):
    open_page(browser, server)
    before = shown(browser)
    _, seq = status(browser)
    set_input(browser, "grip-force", "12.5")
    assert wait_answer(browser, seq) == "ok", browser.find_element(By.ID, "error").text
    after = shown(browser)
    expected = grpc_prediction(client, default_condition(grip_n=12.5))
    assert assert_shown_equal(after, "prediction", expected) >= 3 * 11 + 6
    assert float(after["prediction.gripForceN"]) == pytest.approx(12.5, abs=1e-9)
    assert float(after["prediction.fingers[0].forceN.y"]) > float(before["prediction.fingers[0].forceN.y"]) + 1
    assert json.loads(json.dumps(browser.execute_script("return window.graspViewer.lastRequest.body.condition")))[
        "gripForceN"] == 12.5

    # the grip force free: the minimum-torque answer without a grip constraint
    _, seq = status(browser)
    browser.find_element(By.ID, "grip-hold").click()
    assert wait_answer(browser, seq) == "ok"
    free = default_condition()
    del free["gripForceN"]
    assert assert_shown_equal(shown(browser), "prediction", grpc_prediction(client, free)) >= 3 * 11 + 6
    assert severe_logs(browser) == []


def test_weights_load_and_model_controls(server, client, browser):
    """Each control writes its part of the condition: the page's numbers equal gRPC's for the
    condition built here after each change."""
    open_page(browser, server)
    condition = default_condition()

    def check(change):
        _, seq = status(browser)
        change()
        assert wait_answer(browser, seq) == "ok", browser.find_element(By.ID, "error").text
        assert assert_shown_equal(shown(browser), "prediction", grpc_prediction(client, condition)) >= 39

    condition["weights"] = {"preset": "WEIGHT_PRESET_KB"}
    check(lambda: browser.find_element(By.ID, "weights-kb").click())
    condition["weights"] = {"custom": {"values": [1.0] * 11 + [3.0]}}

    def custom():
        browser.find_element(By.ID, "weights-custom").click()
        set_input(browser, "w-11", "3")
    check(custom)
    del condition["objectWeight"]
    check(lambda: browser.find_element(By.ID, "gravity").click())
    condition["contacts"][2]["normal"] = contact(0, 0, 0, -110)["normal"]
    check(lambda: set_input(browser, "middle-angle", "-110"))
    condition["model"] = "MODEL_VIRTUAL_FINGER"
    check(lambda: Select(browser.find_element(By.ID, "model")).select_by_value("MODEL_VIRTUAL_FINGER"))
    condition["model"] = "MODEL_STABLE_MIN_TORQUE"
    condition["stability"] = {"marginRad": 20 * DEG, "weightNmPerRad": 0.0}

    def stable():
        Select(browser.find_element(By.ID, "model")).select_by_value("MODEL_STABLE_MIN_TORQUE")
        set_input(browser, "stability-margin", "20")
    check(stable)
    assert severe_logs(browser) == []


def test_an_unreachable_contact_shows_the_servers_message(server, client, browser):
    open_page(browser, server)
    _, seq = status(browser)
    set_input(browser, "thumb-y", "-250")
    assert wait_answer(browser, seq) == "error"
    with pytest.raises(GraspError) as caught:
        grpc_prediction(client, default_condition(thumb_y_mm=-250.0))
    error = browser.find_element(By.ID, "error")
    assert error.is_displayed()
    assert error.text == caught.value.message
    assert "thumb" in error.text
    assert error.get_attribute("data-code") == "3"
    values = shown(browser)
    assert values and all(v is None for f, v in values.items() if f.startswith("prediction.")), values
    drawn_without_answer = canvas_pixels(browser)  # the contacts alone: no hand, no forces
    # the failed request is the only SEVERE entry (Chrome logs a 400 answer to fetch)
    assert severe_logs(browser, allowed=[("grasp:predict", "400")]) == []

    # moved back, the error goes and the numbers come back
    _, seq = status(browser)
    set_input(browser, "thumb-y", "-35")
    assert wait_answer(browser, seq) == "ok"
    assert not browser.find_element(By.ID, "error").is_displayed()
    assert assert_shown_equal(shown(browser), "prediction", grpc_prediction(client, default_condition())) >= 39
    drawn = canvas_pixels(browser)
    for hue in ("red", "blue", "green"):  # the fingers' segments and the forces are drawn again
        assert drawn[hue] > 2 * drawn_without_answer[hue], (hue, drawn, drawn_without_answer)


def test_a_batch_steps_through_its_conditions(server, client, browser):
    open_page(browser, server)
    with open(EXAMPLE_BATCH) as f:
        batch = json.load(f)
    request = json_format.ParseDict(batch, pb.EvaluateConditionsRequest())
    answer = as_dict(client.evaluate_message(request))
    assert len(answer["results"]) >= 3

    _, seq = status(browser)
    browser.find_element(By.ID, "batch-file").send_keys(str(EXAMPLE_BATCH))
    for index in range(3):
        if index:
            _, seq = status(browser)
            browser.find_element(By.ID, "next").click()
        assert wait_answer(browser, seq) == "ok", browser.find_element(By.ID, "error").text
        position = browser.find_element(By.ID, "batch-position").text
        assert f"condition {index + 1} of {len(batch['conditions'])}" in position
        assert batch["conditions"][index]["id"] in position
        values = shown(browser)
        result = answer["results"][index]
        assert assert_shown_equal(values, "prediction", result["prediction"]) >= 3 * 11 + 6
        assert assert_shown_equal(values, "angularErrors", result["angularErrors"]) == 3
        assert assert_shown_equal(values, "observed", batch["conditions"][index]["observed"]) == 9
        for finger in ("thumb", "index", "middle"):
            assert browser.find_element(By.ID, f"{finger}-err").text.endswith(" deg")

    _, seq = status(browser)
    browser.find_element(By.ID, "prev").click()
    assert wait_answer(browser, seq) == "ok"
    assert "condition 2 of" in browser.find_element(By.ID, "batch-position").text
    assert assert_shown_equal(shown(browser), "angularErrors", answer["results"][1]["angularErrors"]) == 3

    WebDriverWait(browser, 20).until(lambda d: d.find_element(By.ID, "batch").get_attribute("data-state") == "ok")
    assert assert_shown_equal(shown(browser), "summary", answer["summary"]) == 8  # mean and sd: 3 fingers, pooled
    pixels = canvas_pixels(browser)
    assert pixels["colours"] > 50 and min(pixels["red"], pixels["blue"], pixels["green"]) > 150, pixels
    assert severe_logs(browser) == []

    screenshot = os.environ.get("GRASP_VIEWER_SCREENSHOT")
    if screenshot:
        _, seq = status(browser)
        browser.find_element(By.ID, "next").click()  # condition 3: the fingers' errors are larger
        assert wait_answer(browser, seq) == "ok"
        browser.set_window_size(1500, 1300)
        time.sleep(0.5)  # the view follows the window's size
        browser.save_screenshot(screenshot)


def test_a_server_with_a_token_answers_once_the_page_has_it(browser):
    """With bearer tokens on, the page and health stay open; the calls are refused until the token
    is typed into the page, then answer as gRPC does with it."""
    secured = Server(token="viewer-s3cret")
    try:
        assert open_page(browser, secured) == "error"
        error = browser.find_element(By.ID, "error")
        assert error.is_displayed() and error.get_attribute("data-code") == "16", error.text
        _, seq = status(browser)
        set_input(browser, "token", "viewer-s3cret")
        assert wait_answer(browser, seq) == "ok", browser.find_element(By.ID, "error").text
        with GraspClient(secured.grpc_address, deadline_s=30, token="viewer-s3cret") as c:
            expected = grpc_prediction(c, default_condition())
        assert assert_shown_equal(shown(browser), "prediction", expected) >= 39
        assert severe_logs(browser, allowed=[("grasp:", "401")]) == []
    finally:
        secured.stop()
