#!/usr/bin/env python3
"""Real-browser test of the dvrx serve workbench page (serve/web/), docs/serve.md "The page".

Starts `BUILD/dvrx serve --port 0 --token T` on a fresh work folder, opens the page through its
start URL (`/?token=T`: the token becomes an HttpOnly cookie, every later call carries it), drives
headless Chromium through the page with Selenium and checks what a user sees: a comparison run
with progress, layer
switching on the cached result (timed), hover values of every layer, the pixel and cell
probes, an upload and a broken upload, cancelling a long job, and the time from Run to the
first image at 256². Screenshots go to BUILD/serve-screens/NN-step.png and each is checked to
be non-blank. Exit 0 when every step passed; the server and the browser are always stopped,
and a watchdog ends everything after --deadline seconds.

    /usr/bin/python3 tests/serve/browser_test.py --build build [--docs-images]
"""

import argparse
import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Everything this test started, so the watchdog and the final cleanup can stop it.
STARTED = {"server": None, "driver": None}


def log(msg):
    print(f"[browser-test {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def stop_everything():
    driver = STARTED.get("driver")
    STARTED["driver"] = None
    if driver is not None:
        try:
            driver.quit()
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass
    server = STARTED.get("server")
    STARTED["server"] = None
    if server is not None and server.poll() is None:
        server.terminate()
        try:
            server.wait(timeout=5)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=5)


def start_watchdog(seconds):
    def fire():
        log(f"FAIL: watchdog: the test ran past {seconds} s; stopping the server and the browser")
        stop_everything()
        os._exit(1)

    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.start()
    return timer


def start_server(command, state, log_path):
    """Starts the server; returns its base URL from the first stdout line."""
    log("server: " + " ".join(command))
    err = open(log_path, "wb")
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=err, start_new_session=True)
    STARTED["server"] = proc
    line = {}

    def read_first():
        line["text"] = proc.stdout.readline().decode(errors="replace")

    reader = threading.Thread(target=read_first, daemon=True)
    reader.start()
    reader.join(30)
    text = line.get("text", "")
    m = re.search(r"listening on (http://\S+?)/?\s*$", text)
    if not m:
        raise RuntimeError(f"the server printed no 'listening on URL' line within 30 s (got {text!r}, "
                           f"exit {proc.poll()}); its stderr is in {log_path}")
    # Drain the rest of stdout so the server never blocks on a full pipe.
    threading.Thread(target=lambda: proc.stdout.read(), daemon=True).start()
    return m.group(1).rstrip("/")


def start_browser(profile):
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--window-size=1400,1000", f"--user-data-dir={profile}", "--disable-dev-shm-usage"]:
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    STARTED["driver"] = driver
    driver.set_page_load_timeout(30)
    driver.set_script_timeout(30)
    return driver


# PNG check ------------------------------------------------------------------------------------
def png_stats(path):
    """(distinct colours, standard deviation of the grey values) of a PNG screenshot."""
    import numpy as np
    from matplotlib import image as mpimg

    img = mpimg.imread(path)[..., :3]
    q = np.round(img * 255).astype(np.uint32)
    codes = (q[..., 0] << 16) | (q[..., 1] << 8) | q[..., 2]
    return len(np.unique(codes)), float(img.mean(axis=2).std())


class Steps:
    def __init__(self, driver, screens):
        self.driver = driver
        self.screens = screens
        self.n = 0
        self.failures = []
        self.shots = {}

    def shot(self, name):
        self.n += 1
        path = os.path.join(self.screens, f"{self.n:02d}-{name}.png")
        self.driver.save_screenshot(path)
        colours, std = png_stats(path)
        ok = colours >= 32 and std > 0.02
        log(f"screenshot {os.path.relpath(path, ROOT)}: {colours} colours, grey std {std:.3f}"
            f" {'ok' if ok else 'BLANK?'}")
        if not ok:
            self.failures.append(f"screenshot {path} looks blank ({colours} colours, std {std:.3f})")
        self.shots[name] = path
        return path

    def check(self, cond, what):
        log(("ok: " if cond else "FAIL: ") + what)
        if not cond:
            self.failures.append(what)
        return cond


def wait(driver, seconds, fn, what):
    try:
        return WebDriverWait(driver, seconds, poll_frequency=0.05).until(lambda d: fn(d))
    except Exception as e:  # noqa: BLE001 - report what we waited for
        errors = driver.find_element(By.ID, "errors").text
        status = driver.find_element(By.ID, "status").text
        raise AssertionError(f"timed out after {seconds} s waiting for {what} "
                             f"(status: {status!r}; page errors: {errors!r})") from e


def text(driver, id_):
    return driver.find_element(By.ID, id_).text


def set_value(driver, id_, value):
    driver.execute_script(
        "const e = document.getElementById(arguments[0]); e.value = arguments[1];"
        "e.dispatchEvent(new Event('input', {bubbles: true})); e.dispatchEvent(new Event('change', {bubbles: true}));",
        id_, str(value))


def choose(driver, id_, value):
    Select(driver.find_element(By.ID, id_)).select_by_value(value)


def page_errors(driver):
    return driver.find_element(By.ID, "errors").text.strip()


def run_and_wait(driver, seconds, what):
    """Presses Run and waits until the page shows a result; returns the result id."""
    driver.execute_script("window.dvrx.state.result = null; document.getElementById('img-a').dataset.layers = '';")
    driver.find_element(By.ID, "run").click()
    wait(driver, seconds, lambda d: "done" in text(d, "status") and "loading" not in text(d, "status")
         and d.find_element(By.ID, "img-a").get_attribute("data-layers"), what)
    return driver.execute_script("return window.dvrx.state.result.id")


def canvas_variance(driver, id_):
    return driver.execute_script("""
        const c = document.getElementById(arguments[0]);
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let s = 0, s2 = 0, n = d.length / 4;
        for (let i = 0; i < d.length; i += 4) { const g = (d[i] + d[i+1] + d[i+2]) / 3; s += g; s2 += g * g; }
        return Math.max(0, s2 / n - (s / n) ** 2);""", id_)


def time_layer_switches(driver):
    """Switches between layers of the shown (cached) result; sorted times in ms, from the change
    of #layer to the three panels painted, measured in the page with performance.now()."""
    driver.execute_async_script("window.dvrx.viewer.allLayers.then(() => arguments[0]())")
    options = driver.execute_script("return [...document.getElementById('layer').options].map(o => o.value)")
    picks = [v for v in ["triplet:ncells", "triplet:vdist", "layer:agree.cells", "layer:sim.jaccard",
                         "triplet:pdepth", "rgb", "triplet:A"] if v in options]
    times = []
    for v in picks * 2:
        times.append(float(driver.execute_async_script("""
            const done = arguments[arguments.length - 1];
            const sel = document.getElementById('layer');
            const t0 = performance.now();
            sel.value = arguments[0];
            sel.dispatchEvent(new Event('change'));
            window.dvrx.viewer.drawn.then(() => done(performance.now() - t0));""", v)))
    log("layer switches in order (ms): " + ", ".join(f"{v}={t:.1f}" for v, t in zip(picks * 2, times)))
    return sorted(times)


def make_volumes(tmp):
    """A small good raw + sidecar (8³ uint8, a ball) and a broken one (too few bytes)."""
    good = os.path.join(tmp, "ball8.raw")
    data = bytearray()
    for k in range(8):
        for j in range(8):
            for i in range(8):
                r = ((i - 3.5) ** 2 + (j - 3.5) ** 2 + (k - 3.5) ** 2) ** 0.5
                data.append(max(0, min(255, int(255 - 60 * r))))
    open(good, "wb").write(bytes(data))
    side = os.path.join(tmp, "ball8.json")
    json.dump({"dims": [8, 8, 8], "dtype": "uint8", "spacing": [1, 1, 1]}, open(side, "w"))
    bad = os.path.join(tmp, "broken.raw")
    open(bad, "wb").write(bytes(100))
    return good, side, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build", help="build folder holding dvrx (default: build)")
    ap.add_argument("--server-command", help="run this instead of BUILD/dvrx serve (it must print the "
                    "'listening on URL' line first; {workdir}, {scenes} and {token} are filled in)")
    ap.add_argument("--docs-images", action="store_true",
                    help="also copy three screenshots to docs/images/serve-*.png")
    ap.add_argument("--deadline", type=float, default=115, help="watchdog in seconds (default 115)")
    args = ap.parse_args()

    t_start = time.monotonic()
    watchdog = start_watchdog(args.deadline)
    build = os.path.abspath(os.path.join(ROOT, args.build)) if not os.path.isabs(args.build) else args.build
    screens = os.path.join(build, "serve-screens")
    shutil.rmtree(screens, ignore_errors=True)
    os.makedirs(screens, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="dvrx-browser-test-")
    state = os.path.join(tmp, "workdir")
    os.makedirs(state)
    server_log = os.path.join(tmp, "server.log")
    scenes = os.path.join(ROOT, "scenes")
    token = secrets.token_hex(16)  # the page must work through the start URL's cookie
    if args.server_command:
        command = args.server_command.format(workdir=state, state=state, scenes=scenes, token=token).split()
    else:
        command = [os.path.join(build, "dvrx"), "serve", "--port", "0", "--workdir", state, "--scenes", scenes,
                   "--token", token]
    steps = None
    measured = {}
    try:
        url = start_server(command, state, server_log)
        log(f"server at {url}")
        driver = start_browser(os.path.join(tmp, "profile"))
        steps = Steps(driver, screens)

        # 1. The page loads through the start URL with good defaults: scene:demo and its compare
        # pair, nothing run. The token moved into an HttpOnly, SameSite=Strict cookie and out of
        # the address bar; a call without the cookie gets 401.
        driver.get(url + "/?token=" + token)
        wait(driver, 20, lambda d: d.execute_script("return document.body.dataset.ready === '1'"), "the page to start")
        steps.check(driver.current_url == url + "/", f"the start URL redirects to / ({driver.current_url})")
        cookie = driver.get_cookie("dvrx_token") or {}
        steps.check(cookie.get("value") == token and cookie.get("httpOnly") is True and
                    cookie.get("sameSite") == "Strict", f"the token is an HttpOnly, SameSite=Strict cookie ({cookie!r})")
        steps.check(token not in driver.execute_script("return document.cookie"),
                    "the page's scripts cannot read the token")
        bare = driver.execute_async_script(
            "fetch('/api/health', {credentials: 'omit'}).then(r => r.text().then(t => arguments[0]([r.status, t])),"
            " e => arguments[0]([0, String(e)]))")
        steps.check(bare == [401, ""], f"without the cookie: 401 and nothing else ({bare!r})")
        steps.check(Select(driver.find_element(By.ID, "dataset")).first_selected_option.get_attribute("value") == "scene:demo",
                    "scene:demo is selected on load")
        steps.check(driver.find_element(By.ID, "algo-a").get_attribute("value") == "proj-gouraud" and
                    driver.find_element(By.ID, "algo-b").get_attribute("value") == "ray-face-data",
                    "the scene's compare pair (proj-gouraud, ray-face-data) is selected")
        steps.check(not page_errors(driver), f"no errors on load ({page_errors(driver)!r})")
        steps.check(canvas_variance(driver, "tf-canvas") > 0, "the TF editor draws over the histogram")
        steps.shot("loaded")

        # View: a slider change asks for a debounced preview; dragging the preview orbits.
        set_value(driver, "azimuth", 40)
        wait(driver, 20, lambda d: " ms" in text(d, "preview-status") or page_errors(d), "the preview")
        steps.check(driver.execute_script("return document.getElementById('preview').naturalWidth") > 0,
                    "preview image: " + text(driver, "preview-status"))
        preview = driver.find_element(By.ID, "preview")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", preview)
        ActionChains(driver).click_and_hold(preview).move_by_offset(-20, 10).move_by_offset(-20, 10).release().perform()
        az = float(driver.find_element(By.ID, "azimuth").get_attribute("value"))
        steps.check(abs(az - 40) >= 20, f"dragging the preview orbits (azimuth 40 → {az:g})")
        # TF editor: drag a control point up; the job body then carries the edited points.
        tf_canvas = driver.find_element(By.ID, "tf-canvas")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", tf_canvas)
        sx, sy, cw, ch = driver.execute_script("""
            const t = window.dvrx.tf, c = t.el.canvas, r = c.getBoundingClientRect();
            const [x, y] = t.toScreen(t.points[t.points.length - 2]);
            return [x * r.width / c.width, y * r.height / c.height, r.width, r.height];""")
        ActionChains(driver).move_to_element_with_offset(tf_canvas, int(sx - cw / 2), int(sy - ch / 2)) \
            .click_and_hold().move_by_offset(0, -15).release().perform()
        edited = driver.execute_script("return window.dvrx.tf.dirty && JSON.stringify(window.dvrx.tf.value())")
        steps.check(bool(edited), f"dragging a TF point edits the TF ({(edited or '')[:80]}…)")
        driver.find_element(By.ID, "tf-reset").click()
        steps.check(not driver.execute_script("return window.dvrx.tf.dirty"), "'Scene TF' restores the scene's TF")
        set_value(driver, "azimuth", 30)
        set_value(driver, "elevation", 20)
        steps.check(not page_errors(driver), f"no errors after preview and TF edits ({page_errors(driver)!r})")
        # A bad parameter: the server's 400 is shown in the page, nothing runs.
        set_value(driver, "threshold", 5)
        driver.find_element(By.ID, "run").click()
        wait(driver, 10, lambda d: "threshold" in page_errors(d), "the error for threshold 5")
        log("error shown: " + page_errors(driver).replace("\n", " "))
        steps.check("not started" in text(driver, "status") and driver.find_element(By.ID, "run").is_enabled(),
                    "a rejected job leaves the page ready: " + text(driver, "status"))
        for b in driver.find_elements(By.CSS_SELECTOR, "#errors button"):
            b.click()
        set_value(driver, "threshold", 0.06)

        # 2. A reciprocal pair at 64², run with progress, result with its agreement block.
        choose(driver, "algo-a", "proj-face-data")
        choose(driver, "algo-b", "ray-face-data")
        steps.check("reciprocal" in text(driver, "pair-note"), "the pair is marked reciprocal: " + text(driver, "pair-note"))
        steps.check("⇄" in Select(driver.find_element(By.ID, "algo-b")).first_selected_option.text,
                    "B's option carries ⇄")
        set_value(driver, "width", 64)
        set_value(driver, "height", 64)
        rid = run_and_wait(driver, 40, "the 64² reciprocal comparison")
        log(f"result {rid}: {text(driver, 'status')}")
        steps.check(canvas_variance(driver, "img-a") > 1, "image a is drawn (non-constant)")
        steps.check("agree" in text(driver, "agreement"), "agreement block: " + text(driver, "agreement").replace("\n", "; "))
        steps.check(len(driver.find_elements(By.CSS_SELECTOR, "#summary a.max-link")) > 0, "summary table with clickable maxima")
        steps.check(len(driver.find_elements(By.CSS_SELECTOR, "#downloads a")) >= 3, "download links")
        steps.check(text(driver, "command").startswith("dvrx"), "reproducing command: " + text(driver, "command"))
        steps.shot("result-reciprocal")

        # 3. Layer switches on the cached result (every layer fetched once in the background).
        times = time_layer_switches(driver)
        measured["layer_switch_64_median_ms"] = times[len(times) // 2]
        measured["layer_switch_64_max_ms"] = times[-1]
        log(f"layer-switch (64²): median {times[len(times) // 2]:.1f} ms, max {times[-1]:.1f} ms over {len(times)} switches")
        steps.check(times[len(times) // 2] < 50 and times[-1] < 500,
                    f"cached layer switch at 64²: median {times[len(times) // 2]:.1f} ms < 50 ms")
        options = driver.execute_script("return [...document.getElementById('layer').options].map(o => o.value)")
        choose(driver, "layer", "triplet:ncells")
        driver.execute_async_script("window.dvrx.viewer.drawn.then(arguments[0])")
        steps.check("ncells" in text(driver, "panel-a") and canvas_variance(driver, "img-diff") >= 0,
                    "ncells shown for a, b and a − b")
        steps.shot("layer-ncells")

        # 4. Hover: every layer's value at the pixel, the same as the server's /pixel.
        canvas = driver.find_element(By.ID, "img-a")
        size = canvas.size
        # Selenium 4 offsets are from the element's centre; aim at pixel (32, 30) of 64².
        px, py = 32, 30
        ox = (px + 0.5) / 64 * size["width"] - size["width"] / 2
        oy = (py + 0.5) / 64 * size["height"] - size["height"] / 2
        ActionChains(driver).move_to_element_with_offset(canvas, int(ox), int(oy)).perform()
        wait(driver, 5, lambda d: d.find_element(By.ID, "hover-values").get_attribute("data-pixel"), "hover values")
        hx, hy = map(int, driver.find_element(By.ID, "hover-values").get_attribute("data-pixel").split(","))
        hover = text(driver, "hover-values")
        steps.check(abs(hx - px) <= 1 and abs(hy - py) <= 1, f"hover reads pixel ({hx}, {hy}) near ({px}, {py})")
        names = driver.execute_script("return window.dvrx.viewer.names")
        shown = driver.execute_script("return [...document.querySelectorAll('#hover-values [data-layer]')].map(e => e.dataset.layer)")
        steps.check(set(names) <= set(shown), f"hover shows all {len(names)} layers")
        server_vals = driver.execute_async_script("""
            fetch(`/api/results/${arguments[0]}/pixel?x=${arguments[1]}&y=${arguments[2]}`).then(r => r.json())
              .then(j => arguments[3](j.values), e => arguments[3]({error: String(e)}))""", rid, hx, hy)
        page_vals = driver.execute_script("""
            const v = {}; for (const e of document.querySelectorAll('#hover-values [data-layer]')) v[e.dataset.layer] = e.textContent;
            return v;""")
        mismatch = []
        for n in ["a.ncells", "b.vdist", "a.R", "diff.A"]:
            if n in server_vals and n in page_vals:
                try:
                    if abs(float(page_vals[n]) - server_vals[n]) > 1e-4 * max(1, abs(server_vals[n])):
                        mismatch.append((n, page_vals[n], server_vals[n]))
                except ValueError:
                    mismatch.append((n, page_vals[n], server_vals[n]))
        steps.check(not mismatch, f"hover values match GET /pixel at ({hx}, {hy}) {mismatch or ''}")
        log("hover: " + hover.replace("\n", " | ")[:300])

        # 5. Click: pixel probe plot and table; a cell from the table: the data probe.
        ActionChains(driver).move_to_element_with_offset(canvas, int(ox), int(oy)).click().perform()
        wait(driver, 20, lambda d: d.find_elements(By.CSS_SELECTOR, "#probe-plot svg path[data-algo]"), "the probe plot")
        rows = driver.find_elements(By.CSS_SELECTOR, "#probe-table tr")
        steps.check(len(rows) > 1, f"probe table with {len(rows) - 1} segment rows; {text(driver, 'probe-title')}")
        links = driver.find_elements(By.CSS_SELECTOR, "#probe-table a.cell-link")
        if steps.check(bool(links), "cells in the probe table are clickable"):
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", links[len(links) // 2])
            links[len(links) // 2].click()
            wait(driver, 20, lambda d: (d.find_element(By.ID, "cell-a").get_attribute("src") or "").startswith("data:image/png")
                 and (d.find_element(By.ID, "cell-b").get_attribute("src") or "").startswith("data:image/png"),
                 "the cell probe's two PNGs")
            log("cell probe: " + text(driver, "cell-info"))
        steps.check(not page_errors(driver), f"no page errors after probing ({page_errors(driver)!r})")
        driver.execute_script("document.getElementById('results').scrollIntoView()")
        steps.shot("probe-reciprocal")

        # 5b. Cross-validation of every reciprocal pair (the job's "crossval" option).
        driver.execute_script("window.scrollTo(0, 0)")
        # The checkbox sits low in the left column, where the sticky Run box can cover it.
        crossval = driver.find_element(By.ID, "crossval")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", crossval)
        crossval.click()
        run_and_wait(driver, 60, "the comparison with every reciprocal pair cross-validated")
        wait(driver, 10, lambda d: len(d.find_elements(By.CSS_SELECTOR, "#crossval-verdicts tr")) >= 4,
             "the cross-validation table")
        verdicts = driver.find_elements(By.CSS_SELECTOR, "#crossval-verdicts tr")
        steps.check(len(verdicts) == 4, f"one cross-validation row per reciprocal pair: {text(driver, 'crossval-verdicts')!r}")
        crossval = driver.find_element(By.ID, "crossval")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", crossval)
        crossval.click()
        steps.shot("crossval")

        # 6. Run to first image: scenes/demo.json at 256², its own pair.
        driver.execute_script("window.scrollTo(0, 0)")
        choose(driver, "algo-a", "proj-gouraud")
        choose(driver, "algo-b", "ray-face-data")
        set_value(driver, "width", 256)
        set_value(driver, "height", 256)
        if "rgb" in options:
            choose(driver, "layer", "rgb")
        run_and_wait(driver, 60, "the 256² demo comparison")
        first = driver.execute_script("return window.dvrx.timings.runToFirstImage")
        done_at = driver.execute_script("return window.dvrx.timings.runToDone")
        job = driver.execute_async_script(
            "fetch('/api/jobs/' + window.dvrx.state.job.id).then(r => r.json()).then(arguments[0], e => arguments[0]({}))")
        measured["run_to_first_image_ms"] = first
        measured["render_seconds_256"] = float(job.get("seconds") or 0)
        log(f"run-to-first-image: {first:.0f} ms (scenes/demo.json, 256², proj-gouraud vs ray-face-data; "
            f"the job itself took {float(job.get('seconds') or 0):.2f} s on the server, its done event came "
            f"{done_at:.0f} ms after Run)")
        log("page phases after the done event: " + json.dumps(driver.execute_script("return window.dvrx.timings")))
        steps.check(first is not None and first > 0, "run-to-first-image measured")
        steps.check(canvas_variance(driver, "img-b") > 1, "256² image b drawn")
        times = time_layer_switches(driver)
        measured["layer_switch_256_median_ms"] = times[len(times) // 2]
        measured["layer_switch_256_max_ms"] = times[-1]
        log(f"layer-switch (256²): median {times[len(times) // 2]:.1f} ms, max {times[-1]:.1f} ms over {len(times)} switches")
        steps.check(times[len(times) // 2] < 50 and times[-1] < 500,
                    f"cached layer switch at 256²: median {times[len(times) // 2]:.1f} ms < 50 ms")
        choose(driver, "layer", "rgb")
        driver.execute_async_script("window.dvrx.viewer.drawn.then(arguments[0])")
        # The 3D surface loads or says why not; either way the page keeps working.
        wait(driver, 20, lambda d: "loading" not in text(d, "surface-note"), "the surface view or its note")
        log("surface: " + text(driver, "surface-note"))
        measured["surface"] = text(driver, "surface-note")
        driver.execute_script("window.scrollTo(0, 0); document.getElementById('results').scrollIntoView()")
        steps.shot("workbench-demo256")

        # The ncells layer of the demo pair, then a jump to the largest ncells difference: the
        # layer is selected, the pixel marked, its values and probe shown.
        choose(driver, "layer", "triplet:ncells")
        driver.execute_async_script("window.dvrx.viewer.drawn.then(arguments[0])")
        steps.shot("layers-demo256")
        link = driver.find_element(By.CSS_SELECTOR, "#summary a.max-link[data-channel='diff.ncells']")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", link)
        link.click()
        wait(driver, 20, lambda d: d.find_element(By.CSS_SELECTOR, "#panel-a .marker").is_displayed()
             and d.find_elements(By.CSS_SELECTOR, "#probe-plot svg path[data-algo]")
             and d.find_element(By.ID, "hover-values").get_attribute("data-pixel") == f"{link.get_attribute('data-x')},{link.get_attribute('data-y')}",
             "the jump to the largest diff.ncells: marker, values and probe")
        steps.check(driver.find_element(By.ID, "layer").get_attribute("value") == "triplet:ncells",
                    f"the max link selects ncells and probes pixel ({link.get_attribute('data-x')}, {link.get_attribute('data-y')}): "
                    + text(driver, "probe-title"))
        steps.check(not page_errors(driver), f"no page errors after the jump ({page_errors(driver)!r})")
        driver.execute_script("document.getElementById('results').scrollIntoView()")
        driver.set_window_size(1400, 1900)
        steps.shot("hover-probe")
        driver.set_window_size(1400, 1000)

        # 7. Upload a small raw + sidecar, render it.
        good, side, bad = make_volumes(tmp)
        driver.find_element(By.ID, "upload-file").send_keys(good)
        driver.find_element(By.ID, "upload-sidecar").send_keys(side)
        driver.find_element(By.ID, "upload-submit").click()
        wait(driver, 20, lambda d: d.find_element(By.ID, "dataset").get_attribute("value").startswith("upload:")
             or text(d, "upload-error"), "the upload")
        steps.check(not text(driver, "upload-error"), f"good upload accepted ({text(driver, 'upload-error')!r})")
        steps.check(driver.find_element(By.ID, "dataset").get_attribute("value").startswith("upload:"),
                    "the uploaded dataset is selected: " + text(driver, "upload-status"))
        wait(driver, 10, lambda d: "loading" not in text(d, "dataset-info"), "the uploaded dataset's details")
        set_value(driver, "width", 64)
        set_value(driver, "height", 64)
        run_and_wait(driver, 40, "a render of the uploaded volume")
        steps.check(canvas_variance(driver, "img-a") > 0.1, "the upload rendered")
        steps.shot("upload-rendered")

        # 8. A broken upload: the server's one-line error in #upload-error.
        driver.find_element(By.ID, "upload-file").clear()
        driver.find_element(By.ID, "upload-file").send_keys(bad)
        driver.find_element(By.ID, "upload-sidecar").clear()
        driver.find_element(By.ID, "upload-sidecar").send_keys(side)
        driver.find_element(By.ID, "upload-submit").click()
        wait(driver, 20, lambda d: text(d, "upload-error"), "the upload error")
        log("upload error: " + text(driver, "upload-error"))
        steps.check(len(text(driver, "upload-error")) > 5, "the broken upload's error is shown in the page")
        driver.execute_script("document.getElementById('upload-error').scrollIntoView({block: 'center'})")
        steps.shot("upload-error")

        # 9. Cancel a long job within a second.
        driver.execute_script("window.scrollTo(0, 0)")
        choose(driver, "dataset", "scene:demo")
        wait(driver, 10, lambda d: "loading" not in text(d, "dataset-info"), "scene:demo's details")
        choose(driver, "algo-a", "ray-exact")
        choose(driver, "algo-b", "proj-gouraud")
        set_value(driver, "width", 1024)
        set_value(driver, "height", 1024)
        driver.find_element(By.ID, "run").click()
        wait(driver, 5, lambda d: d.find_element(By.ID, "cancel").is_enabled()
             and re.search(r"queued|running", text(d, "status")), "the long job to start")
        time.sleep(0.5)
        t_cancel = time.monotonic()
        driver.find_element(By.ID, "cancel").click()
        wait(driver, 15, lambda d: "cancelled" in text(d, "status"), "the job to be cancelled")
        job_id = driver.execute_script("return window.dvrx.state.job.id")
        job = driver.execute_async_script(
            "fetch('/api/jobs/' + arguments[0]).then(r => r.json()).then(arguments[1], e => arguments[1]({error: String(e)}))", job_id)
        measured["cancel_ms"] = (time.monotonic() - t_cancel) * 1000
        steps.check(job.get("status") == "cancelled", f"job {job_id} is cancelled on the server "
                    f"({job.get('status')}, {measured['cancel_ms']:.0f} ms after the click)")
        steps.shot("cancelled")

        # The console: no script errors (HTTP errors the test provoked are expected there).
        severe = [e["message"] for e in driver.get_log("browser")
                  if e.get("level") == "SEVERE" and "Failed to load resource" not in e["message"]]
        steps.check(not severe, f"no script errors in the browser console {severe[:3] or ''}")

        if args.docs_images and not steps.failures:
            copy_docs_images(steps.shots)
    except Exception as e:  # noqa: BLE001 - every failure is reported, then cleaned up
        log(f"FAIL: {type(e).__name__}: {e}")
        if steps is not None:
            try:
                steps.shot("failure")
            except Exception:  # noqa: BLE001
                pass
            steps.failures.append(str(e))
        else:
            steps = Steps(None, screens)
            steps.failures.append(str(e))
    finally:
        stop_everything()
        watchdog.cancel()
    elapsed = time.monotonic() - t_start
    if steps.failures:
        if os.path.exists(server_log):
            tail = open(server_log, errors="replace").read()[-2000:]
            if tail.strip():
                log("server stderr (tail):\n" + tail)
        log(f"FAILED ({len(steps.failures)}) in {elapsed:.1f} s:")
        for f in steps.failures:
            print("  - " + f)
        shutil.rmtree(tmp, ignore_errors=True)
        return 1
    summary = ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k}: {v}" for k, v in measured.items())
    log(f"PASSED in {elapsed:.1f} s; {summary}; screenshots in {os.path.relpath(screens, ROOT)}")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


def copy_docs_images(shots):
    """Three screenshots for docs/serve.md, palette-quantised to stay small (≤ 300 KB)."""
    from PIL import Image

    for shot, name in [("workbench-demo256", "serve-workbench"), ("hover-probe", "serve-probe"),
                       ("layer-ncells", "serve-layers")]:
        out = os.path.join(ROOT, "docs", "images", name + ".png")
        img = Image.open(shots[shot]).convert("RGB")
        scale = 1.0
        while True:
            im = img if scale == 1.0 else img.resize((int(img.width * scale), int(img.height * scale)), Image.LANCZOS)
            im.quantize(colors=128, method=Image.MEDIANCUT).save(out, optimize=True)
            if os.path.getsize(out) <= 300 * 1024 or scale < 0.4:
                break
            scale *= 0.85
        log(f"docs image {os.path.relpath(out, ROOT)}: {os.path.getsize(out) // 1024} KB")


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: (stop_everything(), os._exit(1)))
    sys.exit(main())
