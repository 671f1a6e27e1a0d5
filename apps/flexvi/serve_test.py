"""End-to-end test of `flexvi serve` (docs/service.md), run by ctest (label service):
a server on a free loopback port with a temporary registry calibrates a set rendered by
`flexvi synth camera` and is compared with the set's truth; pings are answered during the
job; hostile messages get error replies and leave it up; kill -9 during a job, then a
restart, reports the job interrupted and keeps the finished version; integrity_check.

Run: FLEXVI=build/bin/flexvi /usr/bin/python3 -m pytest -q apps/flexvi/serve_test.py
"""
import json
import os
import signal
import socket
import sqlite3
import subprocess
import tempfile
import time

import pytest
import zmq

FLEXVI = os.environ.get("FLEXVI", "build/bin/flexvi")
PATTERN = "chessboard:9x7:20"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Client:
    """A DEALER socket: requests and replies as JSON, each call with a timeout."""

    counter = 0

    def __init__(self, ctx, address, kind=zmq.DEALER):
        self.kind = kind
        self.sock = ctx.socket(kind)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(address)

    def raw(self, data, timeout=15.0, request_id=None):
        """Sends `data`, returns the reply as JSON. With `request_id`, replies to earlier
        requests that timed out (another id) are skipped."""
        if self.kind == zmq.DEALER:
            self.sock.send_multipart([b"", data])  # the empty delimiter, as REQ sends
        else:
            self.sock.send(data)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not self.sock.poll(int(left * 1000)):
                raise AssertionError("no reply within %.0f s to %r" % (timeout, data[:100]))
            reply = json.loads(self.sock.recv_multipart()[-1])
            if request_id is None or reply.get("id") == request_id:
                return reply

    def call(self, timeout=15.0, **request):
        request.setdefault("version", 1)
        Client.counter += 1
        request["id"] = Client.counter
        return self.raw(json.dumps(request).encode(), timeout, Client.counter)

    def close(self):
        self.sock.close()


class Server:
    def __init__(self, tmp, db, port):
        self.address = "tcp://127.0.0.1:%d" % port
        self.log_path = os.path.join(tmp, "serve_%d.log" % time.monotonic_ns())
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [FLEXVI, "serve", "--bind", self.address, "--db", db, "--image-root", os.path.join(tmp, "root"),
             "--no-cache", "--workers", "2", "--job-threads", "1"],
            stdout=self.log, stderr=subprocess.STDOUT)

    def wait_ready(self, client, timeout=30.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, "flexvi serve exited: " + open(self.log_path).read()
            try:
                if client.call(op="ping", timeout=1.0)["ok"]:
                    return
            except AssertionError:
                pass
        raise AssertionError("flexvi serve did not answer a ping in %.0f s" % timeout)

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


def wait_state(client, job, states, timeout=300.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        r = client.call(op="job", job=job)
        assert r["ok"], r
        if r["state"] in states:
            return r
        time.sleep(0.1)
    raise AssertionError("job %d not %s within %.0f s: %s" % (job, states, timeout, r))


@pytest.fixture(scope="module")
def env():
    with tempfile.TemporaryDirectory(prefix="flexvi_serve_test_") as tmp:
        os.makedirs(os.path.join(tmp, "root"))
        os.makedirs(os.path.join(tmp, "outside"))
        subprocess.run([FLEXVI, "synth", "camera", "--out", os.path.join(tmp, "root", "set"), "--views", "14",
                        "--seed", "3"], check=True, stdout=subprocess.DEVNULL)
        ctx = zmq.Context()
        yield {"tmp": tmp, "ctx": ctx, "db": os.path.join(tmp, "cell.sqlite")}
        ctx.destroy(linger=0)


def camera_request(tmp, images=None, device="cell1/cam1", **options):
    return dict(op="calibrate", kind="camera", device=device,
                images=images or os.path.join(tmp, "root", "set", "*.png"), pattern=PATTERN, approve=True,
                options=options)


def test_non_loopback_bind_is_refused(env):
    r = subprocess.run([FLEXVI, "serve", "--bind", "tcp://0.0.0.0:%d" % free_port(), "--db", env["db"] + ".x"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2, r
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flexvi: error: --bind tcp://0.0.0.0:"), r.stderr
    assert "not a loopback address" in lines[0] and "CURVE" in lines[0], r.stderr
    assert not os.path.exists(env["db"] + ".x")


def test_serve_calibrate_hostile_kill_restart(env):
    tmp, ctx, db = env["tmp"], env["ctx"], env["db"]
    truth = json.load(open(os.path.join(tmp, "root", "set", "ground_truth.json")))
    port = free_port()
    server = Server(tmp, db, port)
    client = Client(ctx, server.address)
    try:
        server.wait_ready(client)
        pong = client.call(op="ping")
        assert pong["ok"] and pong["version"] == 1 and pong["tool_version"].startswith("flexvi "), pong

        # A calibration with the default bootstrap (100 resamples): long enough to ping during it.
        sub = client.call(**camera_request(tmp))
        assert sub["ok"] and sub["state"] == "queued", sub
        job = sub["job"]
        latencies, states = [], set()
        while True:
            t0 = time.monotonic()
            p = client.call(op="ping")
            latencies.append(time.monotonic() - t0)
            assert p["ok"], p
            r = client.call(op="job", job=job)
            states.add(r["state"])
            if r["state"] not in ("queued", "running"):
                break
            time.sleep(0.05)
        assert r["state"] == "done", r
        assert "running" in states, states
        assert max(latencies) < 1.0, "ping took %.3f s during a job" % max(latencies)
        latencies.sort()
        print("ping during the job: %d pings, median %.1f ms, max %.1f ms" % (
            len(latencies), 1000 * latencies[len(latencies) // 2], 1000 * latencies[-1]))

        # Against the rendered truth, as cli_test.sh does, and in units of the std devs.
        cal = r["calibration"]
        cam, sd = cal["result"]["camera"], cal["uncertainty"]["std_dev"]
        for k in ("fx", "fy", "cx", "cy"):
            err = cam[k] - truth["intrinsics"][k]
            assert abs(err) < 5, (k, cam[k], truth["intrinsics"][k])
            assert isinstance(sd[k], float) and abs(err) < 5 * sd[k], (k, err, sd[k])
        assert cal["uncertainty"]["std_dev_method"].startswith("bootstrap over views"), cal["uncertainty"]
        assert cal["result"]["rms_px"] < 0.2 and cal["result"]["views"] == 14 and cam["width"] == 1360
        assert len(cal["inputs"]) == 14 and all(len(i["fnv1a64"]) == 16 for i in cal["inputs"])
        assert cal["current"] is True
        version1 = cal["version"]
        cur = client.call(op="current", device="cell1/cam1")
        assert cur["ok"] and cur["calibration"]["version"] == version1, cur
        ocv = client.call(op="export", device="cell1/cam1", format="opencv")
        assert ocv["ok"] and "camera_matrix" in ocv["text"] and "%YAML" in ocv["text"], ocv
        ros = client.call(op="export", device="cell1/cam1", format="ros")
        assert ros["ok"] and "distortion_model: plumb_bob" in ros["text"], ros

        # Hostile messages: each an error reply, the service stays up.
        hostile = [
            (b"not json at all", "not JSON"),
            (bytes(range(256)), "not JSON"),
            (b"[]", "must be a JSON object"),
            (b"{" * 100000, "not JSON"),
            (b"[" * 100000 + b"]" * 100000, "must be a JSON object"),
            (json.dumps({"version": 1, "op": "shutdown"}).encode(), "unknown op 'shutdown'"),
            (json.dumps({"version": 1, "op": "job", "job": [1]}).encode(), "'job' must be an integer"),
            (json.dumps({"version": 7, "op": "ping"}).encode(), "protocol version 7 is not served"),
            (b" " * (3 << 20), "over the limit of 1048576"),
            (json.dumps(dict(version=1, **camera_request(tmp, images="/etc/*"))).encode(),
             "outside the service's image roots"),
            (json.dumps(dict(version=1, **camera_request(tmp, images=os.path.join(tmp, "root", "..", "outside",
                                                                                  "*.png")))).encode(),
             "outside the service's image roots"),
            (json.dumps(dict(version=1, **camera_request(tmp, rational="yes"))).encode(),
             "option 'rational' must be true or false"),
        ]
        for data, expected in hostile:
            rep = client.raw(data)
            assert rep["ok"] is False and expected in rep["error"], (data[:80], rep)
            assert "\n" not in rep["error"]
        # A REQ client (its own envelope) and a second DEALER at once are served too.
        req = Client(ctx, server.address, zmq.REQ)
        assert req.call(op="ping")["ok"]
        req.close()
        assert server.proc.poll() is None
        assert client.call(op="ping")["ok"]

        # kill -9 during a job (2,000 resamples: it runs for a while).
        sub2 = client.call(**camera_request(tmp, bootstrap_samples=2000))
        assert sub2["ok"], sub2
        running = wait_state(client, sub2["job"], ("running",), timeout=60)
        time.sleep(0.5)
        server.kill9()
        server.stop()
        log = open(server.log_path).read()
        assert " op=calibrate ms=" in log and " op=ping " in log, log[:2000]

        # Restart on the same registry.
        server = Server(tmp, db, port)
        server.wait_ready(client)
        j2 = client.call(op="job", job=sub2["job"])
        assert j2["ok"] and j2["state"] == "interrupted", (running, j2)
        j1 = client.call(op="job", job=job)
        assert j1["state"] == "done" and j1["calibration"]["version"] == version1, j1
        hist = client.call(op="history", device="cell1/cam1")
        assert hist["ok"] and [v["version"] for v in hist["versions"]] == [version1] and hist["current"] == version1
        assert client.call(op="current", device="cell1/cam1")["calibration"]["result"] == cal["result"]
        log = open(server.log_path).read()
        assert "1 unfinished jobs of an earlier run marked interrupted" in log, log
    finally:
        client.close()
        server.stop()
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert con.execute("SELECT version FROM schema_version").fetchone()[0] == 2
    con.close()


def client_cli(*args, timeout=300):
    return subprocess.run([FLEXVI, "client"] + list(args), capture_output=True, text=True, timeout=timeout)


def test_command_line_client_and_a_flooding_client(env):
    tmp, ctx = env["tmp"], env["ctx"]
    truth = json.load(open(os.path.join(tmp, "root", "set", "ground_truth.json")))
    server = Server(tmp, os.path.join(tmp, "client.sqlite"), free_port())
    client = Client(ctx, server.address)
    try:
        server.wait_ready(client)
        r = client_cli("ping", "--server", server.address)
        assert r.returncode == 0 and json.loads(r.stdout)["ok"] is True, r
        r = client_cli("calibrate", "--server", server.address, "--wait", "300", "kind=camera", "device=cli/cam",
                       "images=" + os.path.join(tmp, "root", "set", "*.png"), "pattern=" + PATTERN,
                       "approve:=true", 'options:={"std_dev_method": "covariance"}')
        assert r.returncode == 0, r
        done = json.loads(r.stdout)
        assert done["state"] == "done", done
        cam = done["calibration"]["result"]["camera"]
        for k in ("fx", "fy", "cx", "cy"):
            assert abs(cam[k] - truth["intrinsics"][k]) < 5, (k, cam[k])
        out = os.path.join(tmp, "exported.yaml")
        r = client_cli("export", "--server", server.address, "device=cli/cam", "format=opencv", "-o", out)
        assert r.returncode == 0 and "camera_matrix" in open(out).read(), r
        r = client_cli("job", "--server", server.address, "job:=999")
        assert r.returncode == 2 and r.stderr.strip() == "flexvi: error: no job 999", r
        r = client_cli("ping", "--server", "tcp://127.0.0.1:%d" % free_port(), "--timeout", "1")
        assert r.returncode == 2 and "no reply from" in r.stderr and "within 1 s" in r.stderr, r

        # One client floods (3,000 requests sent without reading a reply); another is still served.
        flood = Client(ctx, server.address)
        n = 3000
        for i in range(n):
            flood.sock.send_multipart([b"", json.dumps({"version": 1, "op": "ping", "id": i}).encode()])
        t0 = time.monotonic()
        assert client.call(op="ping", timeout=10)["ok"]
        other = time.monotonic() - t0
        got = set()
        deadline = time.monotonic() + 60
        while len(got) < n and time.monotonic() < deadline:
            if flood.sock.poll(1000):
                got.add(json.loads(flood.sock.recv_multipart()[-1])["id"])
        flood.close()
        print("flood: %d of %d answered; another client's ping meanwhile %.1f ms" % (len(got), n, 1000 * other))
        assert len(got) == n
        assert server.proc.poll() is None
    finally:
        client.close()
        server.stop()
