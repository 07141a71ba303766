#!/usr/bin/env python3
"""The status page survives a daemon restart, in a real browser: headless Chromium driven through
WebDriver (Debian's chromium-driver; Python's standard library only).

  1. ftd-puppet on a looping real-time replay of cap13; the page at 800x480 (a kiosk panel):
     its avatar stream counts pictures (window.ftdFrames), and the state, fps and avatar are
     above the fold.
  2. The daemon is stopped: the page says "offline". A new daemon on the same port: the page's
     streams reconnect by themselves and the avatar's picture count grows again.
  3. At phone width (390 px) both pictures fit the width.
Screenshots are left in WORK_DIR. Usage: page_restart.py BIN_DIR DATA_DIR MODEL WORK_DIR
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

bin_dir, data, model, work = (os.path.realpath(a) for a in sys.argv[1:5])
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
here = os.path.dirname(os.path.realpath(__file__))
procs = []


def fail(why):
    print("FAIL: " + why)
    for name in sorted(os.listdir(work)):
        if name.startswith("daemon") and name.endswith(".txt"):
            print("--- " + name)
            print("".join(open(os.path.join(work, name)).readlines()[-10:]))
    cleanup()
    sys.exit(1)


def cleanup():
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_daemon(port, n):
    log = open(os.path.join(work, "daemon%d.txt" % n), "w")
    p = subprocess.Popen(
        [os.path.join(bin_dir, "ftd-puppet"), "--config", os.path.join(here, "../../config/ftd-puppet.json"),
         "--set", "tracker.landmarks=/usr/share/dlib/shape_predictor_68_face_landmarks.dat",
         "--source", "replay:%s/cap13_edit2.mp4?loop=1&realtime=1" % data, "--model", model,
         "--target", os.path.join(data, "joconde.jpg"), "--port", str(port)],
        stdout=log, stderr=subprocess.STDOUT)
    procs.append(p)
    deadline = time.time() + 30
    while time.time() < deadline:
        try:
            urllib.request.urlopen("http://127.0.0.1:%d/healthz" % port, timeout=1).read()
            return p
        except OSError:
            time.sleep(0.2)
    fail("ftd-puppet did not answer on port %d" % port)


def stop_daemon(p):
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        fail("ftd-puppet did not stop within 10 s")


class WebDriver:
    def __init__(self, port):
        self.base = "http://127.0.0.1:%d" % port
        self.profile = tempfile.mkdtemp()
        caps = {"capabilities": {"alwaysMatch": {"goog:chromeOptions": {
            "binary": shutil.which("chromium") or "/usr/bin/chromium",
            "args": ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                     "--disable-background-networking", "--disable-component-update", "--disable-sync",
                     "--user-data-dir=" + self.profile, "--window-size=800,480"]}}}}
        self.session = self.call("POST", "/session", caps)["sessionId"]

    def call(self, method, path, body=None):
        req = urllib.request.Request(self.base + path, method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=60) as r:
            return json.loads(r.read() or b"{}").get("value", {})

    def s(self, method, path, body=None):
        return self.call(method, "/session/%s%s" % (self.session, path), body)

    def viewport(self, width, height, mobile=False):
        """The page's viewport exactly (a window's size includes the browser's own bars)."""
        self.s("POST", "/goog/cdp/execute", {"cmd": "Emulation.setDeviceMetricsOverride", "params": {
            "width": width, "height": height, "deviceScaleFactor": 1, "mobile": mobile}})

    def js(self, script):
        return self.s("POST", "/execute/sync", {"script": script, "args": []})

    def screenshot(self, path):
        import base64
        open(path, "wb").write(base64.b64decode(self.s("GET", "/screenshot")))

    def quit(self):
        try:
            self.s("DELETE", "")
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)


def wait_for(what, predicate, seconds):
    deadline = time.time() + seconds
    value = None
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.25)
    fail("%s within %d s (last: %r)" % (what, seconds, value))


if not shutil.which("chromedriver"):
    fail("chromedriver is not installed (scripts/debian-packages.txt: chromium-driver)")
port = free_port()
daemon = start_daemon(port, 1)
driver_port = free_port()
chromedriver = subprocess.Popen(["chromedriver", "--port=%d" % driver_port],
                                stdout=open(os.path.join(work, "chromedriver.txt"), "w"), stderr=subprocess.STDOUT)
procs.append(chromedriver)
deadline = time.time() + 20
while True:
    try:
        urllib.request.urlopen("http://127.0.0.1:%d/status" % driver_port, timeout=1).read()
        break
    except OSError:
        if time.time() > deadline:
            fail("chromedriver did not start")
        time.sleep(0.2)
wd = WebDriver(driver_port)
try:
    wd.viewport(800, 480)
    wd.s("POST", "/url", {"url": "http://127.0.0.1:%d/" % port})
    frames = lambda: wd.js("return window.ftdFrames ? window.ftdFrames.avatar : 0")
    first = wait_for("the avatar stream showing pictures", lambda: frames() >= 10 and frames(), 30)
    state = wait_for("a state on the page", lambda: wd.js(
        "var s=document.getElementById('state').textContent;return s!=='starting'&&s"), 10)
    print("ok: %d avatar pictures on the page, state %s" % (first, state))
    # At 800x480 the state, the fps and the avatar's top are above the fold.
    fold = wd.js("var r=function(i){return document.getElementById(i).getBoundingClientRect();};"
                 "return [r('state').bottom, r('fps').bottom, r('avatar').bottom, r('preview').right,"
                 " window.innerHeight, window.innerWidth, r('avatar').width];")
    print("800x480: state bottom %.0f, fps bottom %.0f, avatar bottom %.0f, camera right %.0f, "
          "viewport %.0fx%.0f, avatar width %.0f" % (fold[0], fold[1], fold[2], fold[3], fold[5], fold[4], fold[6]))
    if fold[4] != 480 or fold[5] != 800:
        fail("the viewport is not 800x480: %r" % fold)
    if not (fold[0] < 480 and fold[1] < 480 and fold[2] <= 481 and fold[3] <= 801 and fold[6] > 100):
        fail("at 800x480 the state, fps or a picture is outside the screen: %r" % fold)
    wd.screenshot(os.path.join(work, "page_800x480.png"))

    stop_daemon(daemon)
    wait_for("the page saying offline", lambda: wd.js("return document.getElementById('state').textContent") == "offline", 10)
    frozen = frames()
    print("ok: daemon stopped, the page says offline (%d pictures so far)" % frozen)
    time.sleep(2)  # the streams' reconnections fail meanwhile and back off
    daemon = start_daemon(port, 2)
    again = wait_for("the avatar updating again after the restart", lambda: frames() >= frozen + 10 and frames(), 30)
    reconnects = wd.js("return window.ftdReconnects")
    state = wait_for("a state after the restart", lambda: wd.js(
        "var s=document.getElementById('state').textContent;return s!=='offline'&&s!=='starting'&&s"), 10)
    print("ok: after the restart the avatar updates again (%d -> %d pictures, %d reconnections), state %s"
          % (frozen, again, reconnects, state))
    wd.screenshot(os.path.join(work, "page_after_restart.png"))

    wd.viewport(390, 844, mobile=True)
    time.sleep(1)
    fit = wd.js("var w=document.documentElement.clientWidth;var a=document.getElementById('avatar').getBoundingClientRect();"
                "var p=document.getElementById('preview').getBoundingClientRect();return [a.right,p.right,w];")
    print("phone width: avatar right %.0f, camera right %.0f, page width %.0f" % tuple(fit))
    if fit[0] > fit[2] + 1 or fit[1] > fit[2] + 1:
        fail("at phone width a picture is cut off: %r" % fit)
    wd.screenshot(os.path.join(work, "page_phone.png"))
finally:
    wd.quit()
stop_daemon(daemon)
cleanup()
print("ok: the page survives a restart; screenshots in " + work)
