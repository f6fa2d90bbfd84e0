"""The interactive 3D view of report.html.

Its frames are checked against the collision API (the boxes the collision check tests, at the
trajectory's own samples) and the first collision against check_collisions; then headless
Chromium (Debian's chromium and chromium-driver, through Selenium) loads the report written by
`cubearm plan --out`: no console error, no network request, the slider moved by a real click
shows the joint values of the trajectory at that time, two screenshots at different times differ
where the arm is and nowhere else in the scene, and Play / Pause start and stop the animation.

Selenium rather than the DevTools protocol by hand: chromedriver gives the browser's console log,
element screenshots and real mouse clicks through one well-kept client, where the raw protocol
would need a websocket client and the event plumbing written here. The screenshots are kept in
$CUBEARM_SCREENSHOTS (default: a temporary folder, printed).
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pytest
from PIL import Image
from scipy.ndimage import binary_dilation
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By

import cubearm
from cubearm.report.view3d import DIV_ID, figure, frame_times
from cubearm.task import load_task, parse_task

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pick_place.toml"


def _array(v: Any) -> np.ndarray:
    """A plotly trace array (a plain list or plotly's base64 typed array) as numpy."""
    if isinstance(v, dict) and "bdata" in v:
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=np.dtype(v["dtype"]))
    return np.asarray(v)


@pytest.fixture(scope="module")
def planned() -> Any:
    return cubearm.plan_task(None, load_task(EXAMPLE))


def test_frames_are_the_collision_models_boxes(planned: Any) -> None:
    traj = planned.trajectory
    fig = json.loads(figure(traj, planned.environment, planned.collision).to_json())
    times = frame_times(traj, planned.collision)
    assert len(fig["frames"]) == len(times) == 200 and times[0] == 0.0 and times[-1] == traj.duration
    q = traj.sample(times)[0]
    corners = traj.robot.boxes(q).vertices()  # (n, m, 8, 3)
    for k in (0, 57, 199):
        mesh = fig["frames"][k]["data"][0]
        got = np.stack([_array(mesh[a]) for a in "xyz"], axis=1)
        assert np.array_equal(got, corners[k].reshape(-1, 3))  # exactly, not nearly
        text = fig["frames"][k]["layout"]["annotations"][0]["text"]
        assert f"t = {times[k]:.3f} s" in text
        assert f"total current {traj.current(times[k:k + 1])[1][0]:.2f} A" in text
    env = fig["data"][3]
    env_corners = np.concatenate([b.vertices() for b in planned.environment]).reshape(-1, 3)
    assert np.array_equal(np.stack([_array(env[a]) for a in "xyz"], axis=1), env_corners)
    assert len(_array(fig["data"][0]["i"])) == 12 * len(traj.robot.boxes(q[0]))


def test_first_collision_is_marked() -> None:
    # a box in the arm's way in the middle of its longest move: the via-points stay free, the
    # trajectory through them collides there
    text = EXAMPLE.read_text(encoding="utf-8")
    free = cubearm.plan_task(None, parse_task(text, "free.toml"))
    traj = free.trajectory
    seg = int(np.argmax(np.diff(traj.via_times)))
    t_mid = float(traj.via_times[seg:seg + 2].mean())
    boxes = traj.robot.boxes(traj.sample(t_mid)[0])
    k = boxes.body.index("link4")
    c = boxes.center[k]
    text = text.replace('check = "error"', "").replace("[collision]\n", '[collision]\ncheck = "warn"\n') + (
        f'\n[[environment.box]]\nname = "post"\ncenter = [{float(c[0])!r}, {float(c[1])!r}, {float(c[2])!r}]\nsize = [0.05, 0.05, 0.05]\n')
    hit = cubearm.plan_task(None, parse_task(text, "hit.toml"))
    assert np.array_equal(hit.via_points, free.via_points)
    col = hit.collision
    assert col is not None and not col.ok and col.pair.b_body == "env" and col.t <= t_mid
    fig = json.loads(figure(hit.trajectory, hit.environment, col).to_json())
    times = frame_times(hit.trajectory, col)
    kc = int(np.flatnonzero(times == col.t)[0])
    assert fig["layout"]["sliders"][0]["steps"][kc]["label"].startswith("collision ")
    assert "first collision at t = " in fig["frames"][kc]["layout"]["annotations"][0]["text"]
    assert "first collision" not in fig["frames"][kc - 1]["layout"]["annotations"][0]["text"]
    marks = [d for d in fig["data"] if d.get("name") == "first collision"]
    assert len(marks) == 1
    # the red outlines are the colliding robot box and the post, at the collision's configuration
    outline = np.stack([_array(marks[0][a]) for a in "xyz"], axis=1).astype(float)
    pts = outline[~np.isnan(outline[:, 0])]
    rb = hit.robot.boxes(hit.trajectory.sample(col.t)[0])
    kk = next(i for i in range(len(rb)) if (rb.body[i], int(rb.index[i])) == col.pair.a)
    want = np.concatenate([rb.vertices()[kk], hit.environment[col.pair.b_index].vertices()[0]])
    assert {tuple(p) for p in pts} == {tuple(p) for p in want}
    assert np.allclose(hit.trajectory.sample(col.t)[0], col.q, atol=1e-12, rtol=0)


# -- in a browser ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plan")
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(EXAMPLE), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0 and p.stderr == "", p.stderr  # no progress drawn into a pipe
    page = out / "report.html"
    html = page.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=", html), "every script is inline"
    return page


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    o = webdriver.ChromeOptions()
    o.binary_location = shutil.which("chromium") or "/usr/bin/chromium"  # Debian's package (scripts/test)
    for a in ("--headless=new", "--no-sandbox", "--window-size=900,900", "--disable-dev-shm-usage",
              # WebGL on the CPU (no GPU here): SwiftShader, which Chromium no longer falls back to by itself
              "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    d = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"), options=o)
    try:
        yield d
    finally:
        d.quit()


def _wait(f: Callable[[], Any], timeout: float = 30.0, what: str = "") -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = f()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _js(d: Any, body: str, *args: Any) -> Any:
    return d.execute_script(f"const g = document.getElementById('{DIV_ID}'); {body}", *args)


def _shot(el: Any, path: Path) -> np.ndarray:
    png = el.screenshot_as_png
    path.write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _arm(img: np.ndarray) -> np.ndarray:
    """Pixels in the arm's colours: saturated (the links' colours), unlike the grey base, the cell,
    the background, the text and the lines."""
    hi, lo = img.max(axis=2), img.min(axis=2)
    return (hi - lo > 0.35 * hi) & (hi > 60)


def _slide_to(d: Any, fraction: float) -> tuple[int, str]:
    """Clicks the slider's rail at ``fraction`` of its length; returns the step shown and the text."""
    _js(d, "window.__animated = 0; g.once('plotly_animated', () => { window.__animated = 1; });")
    rail = d.find_element(By.CSS_SELECTOR, f"#{DIV_ID} .slider-rail-touch-rect")
    w = rail.rect["width"]
    ActionChains(d).move_to_element_with_offset(rail, int(-w / 2 + fraction * w), 0).click().perform()
    _wait(lambda: d.execute_script("return window.__animated"), what="the slider's animation")
    return _shown(d)


def _shown(d: Any) -> tuple[int, str]:
    """The slider's step and the annotation's text, once WebGL has drawn the current frame."""
    d.execute_async_script("const done = arguments[0]; requestAnimationFrame(() => requestAnimationFrame(done));")
    return _js(d, f"return [g._fullLayout.sliders[0].active, "
                  f"document.querySelector('#{DIV_ID} .annotation-text').textContent];")


def test_report_in_chromium(report: Path, browser: Any, tmp_path_factory: pytest.TempPathFactory) -> None:
    d = browser
    shots = Path(os.environ.get("CUBEARM_SCREENSHOTS") or tmp_path_factory.mktemp("screenshots"))
    shots.mkdir(parents=True, exist_ok=True)
    d.get(report.as_uri())
    el = _wait(lambda: d.find_elements(By.CSS_SELECTOR, f"#{DIV_ID} .gl-container canvas"), what="the 3D scene")
    el = d.find_element(By.ID, DIV_ID)
    d.execute_script("arguments[0].scrollIntoView()", el)
    task = load_task(EXAMPLE)
    traj = cubearm.plan_task(None, task).trajectory
    times = frame_times(traj)

    where = "return arguments[0].getBoundingClientRect().toJSON();"
    k0, text0 = _shown(d)
    rect0 = d.execute_script(where, el)
    a = _shot(el, shots / "view3d_t0.png")
    k1, text1 = _slide_to(d, 0.4)
    b = _shot(el, shots / "view3d_t1.png")
    assert d.execute_script(where, el) == rect0  # the same view of the page: pixels compare
    print(f"\nscreenshots: {shots}/view3d_t0.png (t = {times[k0]:.3f} s), view3d_t1.png (t = {times[k1]:.3f} s)")
    assert k0 == 0 and 0.3 * len(times) < k1 < 0.5 * len(times)
    for k, text in ((k0, text0), (k1, text1)):  # the shown joint values are the trajectory's
        assert f"t = {times[k]:.3f} s" in text, text
        q = traj.sample(times[k])[0]
        shown = [float(v) for v in re.search(r"q = \[(.*)\] deg", text).group(1).split(", ")]  # type: ignore[union-attr]
        assert np.allclose(shown, np.degrees(q), atol=0.051, rtol=0), (shown, np.degrees(q))
        assert f"total current {traj.current([times[k]])[1][0]:.2f} A" in text

    # the scene between the annotation and the slider: what changed is where the arm was or is
    top = int(_js(d, f"return document.querySelector('#{DIV_ID} .annotation').getBoundingClientRect().bottom"
                     " - g.getBoundingClientRect().top;")) + 2
    bottom = int(_js(d, f"return document.querySelector('#{DIV_ID} .slider-container').getBoundingClientRect().top"
                        " - g.getBoundingClientRect().top;")) - 2
    ma, mb = _arm(a[top:bottom]), _arm(b[top:bottom])
    assert ma.sum() > 1500 and mb.sum() > 1500, (ma.sum(), mb.sum())  # the arm is drawn both times
    changed = np.abs(a[top:bottom] - b[top:bottom]).max(axis=2) > 40
    arm = binary_dilation(ma | mb, iterations=4)
    assert (ma ^ mb).sum() > 0.5 * min(ma.sum(), mb.sum())  # it moved
    assert changed.sum() > 1500
    outside = (changed & ~arm).sum() / changed.sum()
    assert outside < 0.05, f"{100 * outside:.1f}% of the changed pixels are away from the arm"
    print(f"arm pixels {ma.sum()} and {mb.sum()}, in one only {(ma ^ mb).sum()}; changed pixels {changed.sum()}, "
          f"{100 * outside:.2f}% of them away from the arm")

    # Play moves the slider on by itself; Pause stops it
    buttons = {b.text: b for b in d.find_elements(By.CSS_SELECTOR, f"#{DIV_ID} .updatemenu-button")}
    assert set(buttons) == {"Play", "Pause"}
    start = k1
    buttons["Play"].click()
    _wait(lambda: _js(d, "return g._fullLayout.sliders[0].active;") > start + 1, what="Play to advance the slider")
    # a click dispatched in the page: chromedriver's own input waits for the busy renderer (SwiftShader
    # draws each frame on the CPU, slower than the frames come) for tens of seconds
    d.execute_script("arguments[0].dispatchEvent(new MouseEvent('click', {bubbles: true}));", buttons["Pause"])
    paused = _js(d, "return g._fullLayout.sliders[0].active;")
    d.execute_async_script("const done = arguments[0]; setTimeout(done, 600);")  # about 8 frames' time
    assert _js(d, "return g._fullLayout.sliders[0].active;") <= paused + 1

    errors = [e for e in d.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == [], errors
    urls = {json.loads(e["message"])["message"]["params"]["request"]["url"] for e in d.get_log("performance")
            if json.loads(e["message"])["message"]["method"] == "Network.requestWillBeSent"}
    assert urls and all(u.startswith(("file:", "data:", "blob:")) for u in urls), urls
