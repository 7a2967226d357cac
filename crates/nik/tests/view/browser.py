"""Drives a nik view (view.html) in headless Chromium through Playwright.

Run by crates/nik/tests/view.rs (inside `unshare --net`: the browser opens
a local file and can reach no network), or by hand:

    python browser.py check VIEW.html          # loads, plays, seeks, checks pixels
    python browser.py fps VIEW.html            # frames per second while playing
    python browser.py shot VIEW.html OUT.png --at 0.6   # a screenshot at 60 % of the path

Prints one JSON object on stdout. Uses Debian's chromium
(/usr/bin/chromium, or $NIK_CHROMIUM), never a downloaded browser.
"""

import argparse
import io
import json
import os
import subprocess
import sys
import tempfile
import time

from PIL import Image
from playwright.sync_api import sync_playwright

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
VIEWPORT = {"width": 1000, "height": 700}
TRAIL = (0xFF, 0x9D, 0x2E)  # the first track's colour in view.js


def chromium():
    return os.environ.get("NIK_CHROMIUM", "/usr/bin/chromium")


def chromium_version():
    try:
        out = subprocess.run([chromium(), "--version"], capture_output=True, text=True, timeout=30)
        return out.stdout.strip()
    except OSError as e:
        return f"unknown ({e})"


def open_view(p, html, profile):
    ctx = p.chromium.launch_persistent_context(
        profile,
        executable_path=chromium(),
        headless=True,
        args=FLAGS,
        viewport=VIEWPORT,
        device_scale_factor=1,
    )
    page = ctx.pages[0] if ctx.pages else ctx.new_page()
    errors = {"console": [], "page": []}
    page.on("console", lambda m: m.type == "error" and errors["console"].append(m.text))
    page.on("pageerror", lambda e: errors["page"].append(str(e)))
    page.goto("file://" + os.path.abspath(html))
    page.wait_for_function("window.nikView !== undefined", timeout=30000)
    return ctx, page, errors


def shot(page):
    return Image.open(io.BytesIO(page.screenshot())).convert("RGB")


def differing(a, b, tol=24):
    pa, pb = a.load(), b.load()
    n = 0
    for y in range(0, a.height, 2):
        for x in range(0, a.width, 2):
            if sum(abs(u - v) for u, v in zip(pa[x, y], pb[x, y])) > tol:
                n += 1
    return n * 4


def is_trail(c):
    return abs(c[0] - TRAIL[0]) < 40 and abs(c[1] - TRAIL[1]) < 50 and abs(c[2] - TRAIL[2]) < 60


def near_trail(img, x, y, r=2):
    px = img.load()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            u, v = int(round(x)) + dx, int(round(y)) + dy
            if 0 <= u < img.width and 0 <= v < img.height and is_trail(px[u, v]):
                return True
    return False


def check(html, out_dir):
    res = {"chromium": chromium_version()}
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        ctx, page, errors = open_view(p, html, profile)
        steps = page.evaluate("nikView.steps()")
        res["steps"] = steps
        page.wait_for_timeout(300)
        a = shot(page)
        # The slider moves the arm.
        page.locator("#nik-slider").fill(str(steps // 2))
        page.wait_for_timeout(300)
        res["step_after_slider"] = page.evaluate("nikView.step()")
        b = shot(page)
        res["changed_pixels"] = differing(a, b)
        # Play: the step advances and frames are drawn.
        page.locator("#nik-slider").fill("0")
        f0 = page.evaluate("nikView.frames()")
        page.click("#nik-play")
        page.wait_for_timeout(1500)
        res["playing"] = page.evaluate("nikView.isPlaying()")
        res["step_after_play"] = page.evaluate("nikView.step()")
        res["frames_while_playing"] = page.evaluate("nikView.frames()") - f0
        page.click("#nik-play")
        page.wait_for_timeout(200)
        res["paused"] = not page.evaluate("nikView.isPlaying()")
        # The whole trail, then its pixels against the projection: every
        # sampled tool point lands on trail-coloured pixels, and points
        # away from the trail do not.
        page.locator("#nik-slider").fill(str(steps - 1))
        page.evaluate("nikView.showArms(false)")
        page.wait_for_timeout(300)
        c = shot(page)
        page.evaluate("nikView.showArms(true)")
        samples = page.evaluate(
            """(n) => { const v = nikView, N = v.steps(), out = [];
                 for (let i = 0; i < n; i++) {
                   const s = Math.floor(i * (N - 1) / (n - 1));
                   const t = v.tool(s); out.push(v.project(t[0], t[1], t[2])); }
                 return out; }""",
            60,
        )
        on = [s for s in samples if s is not None]
        # The arms are hidden for this picture (they are drawn over the
        # trail); points under the control panel are not checked.
        panel = page.evaluate(
            "(() => { const r = document.getElementById('nik-panel').getBoundingClientRect();"
            " return [r.left, r.top, r.right, r.bottom]; })()"
        )
        free = [s for s in on if not (panel[0] - 4 <= s[0] <= panel[2] + 4 and panel[1] - 4 <= s[1] <= panel[3] + 4)]
        res["trail_samples"] = len(free)
        res["trail_hits"] = sum(1 for s in free if near_trail(c, s[0], s[1]))
        # Off the trail: a grid of points, kept where no projected trail
        # point is within 12 px, must not be trail-coloured.
        dense = page.evaluate(
            """() => { const v = nikView, N = v.steps(), out = [];
                 for (let s = 0; s < N; s++) { const t = v.tool(s); out.push(v.project(t[0], t[1], t[2])); }
                 return out.filter((p) => p !== null); }"""
        )
        grid = []
        for gy in range(20, VIEWPORT["height"] - 20, 23):
            for gx in range(20, VIEWPORT["width"] - 20, 23):
                if panel[0] - 4 <= gx <= panel[2] + 4 and panel[1] - 4 <= gy <= panel[3] + 4:
                    continue
                if all((gx - q[0]) ** 2 + (gy - q[1]) ** 2 > 144 for q in dense):
                    grid.append((gx, gy))
        px = c.load()
        res["off_trail_samples"] = len(grid)
        res["off_trail_orange"] = sum(1 for g in grid if is_trail(px[g[0], g[1]]))
        if out_dir:
            a.save(os.path.join(out_dir, "start.png"))
            b.save(os.path.join(out_dir, "middle.png"))
            c.save(os.path.join(out_dir, "end.png"))
        res["console_errors"] = errors["console"]
        res["page_errors"] = errors["page"]
        ctx.close()
    return res


def fps(html, seconds):
    res = {"chromium": chromium_version(), "viewport": VIEWPORT, "seconds": seconds}
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        ctx, page, errors = open_view(p, html, profile)
        res["steps"] = page.evaluate("nikView.steps()")
        page.click("#nik-play")
        page.wait_for_timeout(500)
        m = page.evaluate(
            """(ms) => new Promise((done) => {
                 const ts = [], f0 = nikView.frames(), s0 = nikView.step();
                 function f(t) { ts.push(t);
                   if (t - ts[0] < ms) requestAnimationFrame(f);
                   else done({ ts: ts, frames: nikView.frames() - f0, s0: s0, s1: nikView.step() }); }
                 requestAnimationFrame(f); })""",
            seconds * 1000,
        )
        ts = m["ts"]
        span = (ts[-1] - ts[0]) / 1000
        gaps = sorted(b - a for a, b in zip(ts, ts[1:]))
        res["raf_callbacks"] = len(ts)
        res["frames_drawn"] = m["frames"]
        res["fps"] = round((len(ts) - 1) / span, 1)
        res["frames_drawn_per_s"] = round(m["frames"] / span, 1)
        res["median_frame_ms"] = round(gaps[len(gaps) // 2], 2)
        res["p95_frame_ms"] = round(gaps[int(len(gaps) * 0.95)], 2)
        res["steps_advanced"] = (m["s1"] - m["s0"]) % res["steps"]
        page.click("#nik-play")
        # What one frame costs to draw, past the display's 60 Hz: 200
        # frames drawn back to back, stepping along the path (the trail
        # grows), and while orbiting (every frame redraws the whole trail
        # and the target path).
        res["draw_ms_playing"], res["draw_ms_orbiting"] = page.evaluate(
            """() => { const v = nikView, N = v.steps(), n = 200, out = [];
                 for (const orbit of [false, true]) {
                   v.setStep(0); v.render();
                   const t0 = performance.now();
                   for (let i = 1; i <= n; i++) {
                     if (orbit) v.orbit(0.01);
                     v.setStep(Math.floor(i * (N - 1) / n)); v.render(); }
                   out.push(Math.round((performance.now() - t0) / n * 100) / 100); }
                 return out; }"""
        )
        res["console_errors"] = errors["console"]
        res["page_errors"] = errors["page"]
        ctx.close()
    return res


def screenshot(html, out, at, camera):
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        ctx, page, errors = open_view(p, html, profile)
        if camera:
            az, el, zoom = camera
            page.evaluate(
                "([az, el, zoom]) => { const c = nikView.camera; c.az = az; c.el = el; c.dist *= zoom; }",
                [az, el, zoom],
            )
            page.evaluate("window.dispatchEvent(new Event('resize'))")
        steps = page.evaluate("nikView.steps()")
        page.locator("#nik-slider").fill(str(int(at * (steps - 1))))
        page.wait_for_timeout(400)
        page.screenshot(path=out)
        res = {"console_errors": errors["console"], "page_errors": errors["page"], "out": out}
        ctx.close()
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["check", "fps", "shot"])
    ap.add_argument("html")
    ap.add_argument("out", nargs="?")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--at", type=float, default=0.6)
    ap.add_argument("--camera", type=lambda s: [float(v) for v in s.split(",")])
    a = ap.parse_args()
    t0 = time.time()
    if a.mode == "check":
        res = check(a.html, a.out)
    elif a.mode == "fps":
        res = fps(a.html, a.seconds)
    else:
        res = screenshot(a.html, a.out, a.at, a.camera)
    res["wall_s"] = round(time.time() - t0, 2)
    json.dump(res, sys.stdout)
    print()


if __name__ == "__main__":
    main()
