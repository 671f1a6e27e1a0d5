"""End-to-end test of `flexvi serve` (docs/service.md), run by ctest (label service):
a server on a free loopback port with a temporary registry calibrates a set rendered by
`flexvi synth camera` and is compared with the set's truth; pings are answered during the
job; hostile messages get error replies and leave it up; kill -9 during a job, then a
restart, reports the job interrupted and keeps the finished version; integrity_check.

Run: FLEXVI=build/bin/flexvi /usr/bin/python3 -m pytest -q apps/flexvi/serve_test.py
"""
import importlib.util
import json
import os
import signal
import socket
import sqlite3
import stat
import subprocess
import sys
import tempfile
import threading
import time

import pytest
import zmq

FLEXVI = os.environ.get("FLEXVI", "build/bin/flexvi")
PATTERN = "chessboard:9x7:20"
SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load_source_module(name, relative_path):
    """A module of the repository by its path (the Python client needs no compiled flexvi)."""
    spec = importlib.util.spec_from_file_location(name, os.path.join(SOURCE, relative_path))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


serve_load = load_source_module("serve_load", "bench/serve_load.py")
service_client = load_source_module("service_client", "python/flexvi/service_client.py")


def intrinsics(result):
    """fx, fy, cx, cy of a camera result (the CLI's JSON: camera_matrix)."""
    k = result["camera_matrix"]
    return {"fx": k[0][0], "fy": k[1][1], "cx": k[0][2], "cy": k[1][2]}


def projected(full, part):
    """`full` reduced to the fields `part` has (dicts by key, lists element by element)."""
    if isinstance(full, dict) and isinstance(part, dict):
        return {k: projected(full[k], v) for k, v in part.items() if k in full}
    if isinstance(full, list) and isinstance(part, list) and len(full) == len(part):
        return [projected(f, p) for f, p in zip(full, part)]
    return full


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
    def __init__(self, tmp, db, port, *extra):
        self.address = "tcp://127.0.0.1:%d" % port
        self.log_path = os.path.join(tmp, "serve_%d.log" % time.monotonic_ns())
        self.log = open(self.log_path, "w")
        defaults = [] if "--workers" in extra else ["--workers", "2"]
        self.proc = subprocess.Popen(
            [FLEXVI, "serve", "--bind", self.address, "--db", db, "--image-root", os.path.join(tmp, "root"),
             "--no-cache", "--job-threads", "1"] + defaults + list(extra),
            stdout=self.log, stderr=subprocess.STDOUT)

    def log_text(self):
        self.log.flush()
        return open(self.log_path).read()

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
    assert "not a loopback address" in lines[0] and "--curve-secret" in lines[0], r.stderr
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
        cam, sd = intrinsics(cal["result"]), cal["uncertainty"]["std_dev"]
        for k in ("fx", "fy", "cx", "cy"):
            err = cam[k] - truth["intrinsics"][k]
            assert abs(err) < 5, (k, cam[k], truth["intrinsics"][k])
            assert isinstance(sd[k], float) and abs(err) < 5 * sd[k], (k, err, sd[k])
        assert cal["uncertainty"]["std_dev_method"].startswith("bootstrap over views"), cal["uncertainty"]
        assert cal["result"]["rms"] < 0.2 and len(cal["result"]["views_used"]) == 14
        assert cal["result"]["image_width"] == 1360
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
             "must not hold '..'"),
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

        # kill -9 during a job (100,000 resamples: it runs for seconds; 2,000 took under the
        # half second below once the resamples took chord steps).
        sub2 = client.call(**camera_request(tmp, bootstrap_samples=100000))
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
    assert con.execute("SELECT version FROM schema_version").fetchone()[0] == 3
    con.close()


def client_cli(*args, timeout=300):
    return subprocess.run([FLEXVI, "client"] + list(args), capture_output=True, text=True, timeout=timeout)


def test_command_line_client_and_a_flooding_client(env):
    tmp, ctx = env["tmp"], env["ctx"]
    truth = json.load(open(os.path.join(tmp, "root", "set", "ground_truth.json")))
    server = Server(tmp, os.path.join(tmp, "client.sqlite"), free_port(), "--client-queue", "8")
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
        cam = intrinsics(done["calibration"]["result"])
        for k in ("fx", "fy", "cx", "cy"):
            assert abs(cam[k] - truth["intrinsics"][k]) < 5, (k, cam[k])
        # One implementation: `flexvi calibrate camera` with the same settings gives the same result.
        r = subprocess.run([FLEXVI, "calibrate", "camera", "--images", os.path.join(tmp, "root", "set", "*.png"),
                            "--pattern", PATTERN, "--std-dev-method", "covariance", "--no-cache", "--json",
                            "-o", os.path.join(tmp, "cli_camera.yaml")], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r
        cli = json.loads(r.stdout)
        result = done["calibration"]["result"]
        # The result is the CLI's JSON, every field (ops/calibrate_camera_json.h), the report's
        # data too (each corner's residual, the projection uncertainty maps); number for number
        # with one thread on both sides: python/tests/test_parity.py.
        assert set(cli) == set(result), set(cli) ^ set(result)
        for key, value in result.items():
            assert projected(cli[key], value) == value, key
        assert len(result["views_used"]) == 14 and len(result["camera_matrix"]) == 3
        out = os.path.join(tmp, "exported.yaml")
        r = client_cli("export", "--server", server.address, "device=cli/cam", "format=opencv", "-o", out)
        assert r.returncode == 0 and "camera_matrix" in open(out).read(), r
        r = client_cli("job", "--server", server.address, "job:=999")
        assert r.returncode == 2 and r.stderr.strip() == "flexvi: error: no job 999", r
        r = client_cli("ping", "--server", "tcp://127.0.0.1:%d" % free_port(), "--timeout", "1")
        assert r.returncode == 2 and "no reply from" in r.stderr and "within 1 s" in r.stderr, r

        # One client floods (3,000 requests sent without reading a reply): beyond its queue of 8
        # it gets `busy` replies at once; another client is served meanwhile, never busy.
        flood = Client(ctx, server.address)
        n = 3000
        for i in range(n):
            flood.sock.send_multipart([b"", json.dumps({"version": 1, "op": "ping", "id": i}).encode()])
        others = []
        for _ in range(20):
            t0 = time.monotonic()
            r = client.call(op="ping", timeout=10)
            others.append(time.monotonic() - t0)
            assert r["ok"] is True and "busy" not in r, r
        replies = {}
        deadline = time.monotonic() + 60
        while len(replies) < n and time.monotonic() < deadline:
            if flood.sock.poll(1000):
                r = json.loads(flood.sock.recv_multipart()[-1])
                replies[r["id"]] = r
        flood.close()
        busy = [r for r in replies.values() if r.get("busy")]
        served = [r for r in replies.values() if r.get("ok") is True]
        print("flood: %d of %d answered, %d served, %d busy; another client's 20 pings meanwhile: max %.1f ms" % (
            len(replies), n, len(served), len(busy), 1000 * max(others)))
        assert len(replies) == n and len(busy) + len(served) == n
        assert busy and served, (len(busy), len(served))
        assert all(r["ok"] is False and r["retry_after_ms"] == 200 and
                   r["error"].startswith("busy: this client has 8 requests waiting") for r in busy), busy[0]
        assert server.proc.poll() is None
        assert " op=? ms=" in server.log_text() and " busy\n" in server.log_text()
    finally:
        client.close()
        server.stop()


def curve_socket(ctx, address, server_public=None, public=None, secret=None):
    """A DEALER with CURVE keys (pyzmq's own CURVE client) or, without keys, plain."""
    sock = ctx.socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    if server_public:
        sock.curve_serverkey = server_public.encode()
        sock.curve_publickey = public.encode()
        sock.curve_secretkey = secret.encode()
    sock.connect(address)
    return sock


def ping_over(sock, timeout):
    """The reply to a ping, or None when none comes within `timeout` (a refused CURVE
    handshake leaves the DEALER without a peer: then even the send times out)."""
    sock.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
    try:
        sock.send_multipart([b"", b'{"version": 1, "op": "ping", "id": "p"}'])
    except zmq.Again:
        return None
    if not sock.poll(int(timeout * 1000)):
        return None
    return json.loads(sock.recv_multipart()[-1])


def key_field(path, field):
    for line in open(path):
        if line.startswith(field + " = "):
            return line.split(" = ", 1)[1].strip()
    raise AssertionError("no %s in %s" % (field, path))


def test_curve_serves_authorized_keys_only(env):
    tmp, ctx = env["tmp"], env["ctx"]
    assert zmq.has("curve"), "Debian's libzmq5 has CURVE"
    keys = os.path.join(tmp, "keys")
    os.makedirs(os.path.join(keys, "clients"))
    for name in ("server", "clients/robot1", "intruder"):
        r = subprocess.run([FLEXVI, "keygen", os.path.join(keys, name)], capture_output=True, text=True)
        assert r.returncode == 0, r
    secret = os.path.join(keys, "server.key_secret")
    assert stat.S_IMODE(os.stat(secret).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(os.path.join(keys, "server.key")).st_mode) == 0o644
    before = open(secret).read()
    r = subprocess.run([FLEXVI, "keygen", os.path.join(keys, "server")], capture_output=True, text=True)
    assert r.returncode == 2 and "exists: keys are never overwritten" in r.stderr, r
    assert open(secret).read() == before
    # The keys are ZeroMQ's: pyzmq derives the same public key from the secret one.
    assert zmq.curve_public(key_field(secret, "secret-key").encode()).decode() == key_field(secret, "public-key")

    # CURVE forced on a loopback bind (the sandbox's only safe address); a non-loopback bind
    # with the same keys is accepted by the same check (ServiceTest.ANonLoopbackBindNeedsCurveAndKeys).
    server = Server(tmp, os.path.join(tmp, "curve.sqlite"), free_port(), "--curve-secret", secret,
                    "--authorized-keys", os.path.join(keys, "clients"))
    server_public = key_field(os.path.join(keys, "server.key"), "public-key")
    robot = os.path.join(keys, "clients", "robot1.key_secret")
    intruder = os.path.join(keys, "intruder.key_secret")
    try:
        good = curve_socket(ctx, server.address, server_public, key_field(robot, "public-key"),
                            key_field(robot, "secret-key"))
        deadline = time.monotonic() + 30
        pong = None
        while pong is None and time.monotonic() < deadline:
            assert server.proc.poll() is None, server.log_text()
            pong = ping_over(good, 1.0)
        assert pong and pong["ok"] is True, pong
        # An unknown key, and a client without encryption: no reply, and the service goes on.
        bad = curve_socket(ctx, server.address, server_public, key_field(intruder, "public-key"),
                           key_field(intruder, "secret-key"))
        plain = curve_socket(ctx, server.address)
        assert ping_over(bad, 2.0) is None
        assert ping_over(plain, 2.0) is None
        # A client that has the right public key but a forged secret: refused too.
        forged = curve_socket(ctx, server.address, server_public, key_field(robot, "public-key"),
                              zmq.curve_keypair()[1].decode())
        assert ping_over(forged, 2.0) is None
        for sock in (bad, plain, forged):
            sock.close()
        assert server.proc.poll() is None
        assert ping_over(good, 5.0)["ok"] is True
        good.close()
        log = server.log_text()
        assert "client=key:robot1 op=ping" in log, log
        assert "refused: CURVE key %s is not in --authorized-keys" % key_field(intruder, "public-key") in log, log

        # flexvi client with keys, and without.
        r = client_cli("ping", "--server", server.address, "--server-key", os.path.join(keys, "server.key"),
                       "--curve-secret", robot)
        assert r.returncode == 0 and json.loads(r.stdout)["ok"] is True, r
        r = client_cli("ping", "--server", server.address, "--timeout", "1")
        assert r.returncode == 2 and "no reply from" in r.stderr and "CURVE" in r.stderr, r
        # The Python client module with keys.
        with service_client.Client(server.address, server_key=os.path.join(keys, "server.key"),
                                   curve_secret=robot) as c:
            assert c.ping()["ok"] is True
        with service_client.Client(server.address, timeout=1.0, server_key=os.path.join(keys, "server.key"),
                                   curve_secret=intruder) as c:
            with pytest.raises(service_client.ServiceError, match="no reply"):
                c.ping()
    finally:
        server.stop()
    # Bad key configurations: one line, exit 2, nothing bound or created.
    os.chmod(secret, 0o644)
    r = subprocess.run([FLEXVI, "serve", "--db", os.path.join(tmp, "k.sqlite"), "--curve-secret", secret,
                        "--authorized-keys", os.path.join(keys, "clients")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "flexvi: error: the secret key file %s is readable by others (mode 0644): chmod 600 %s" % (secret, secret)], r
    os.chmod(secret, 0o600)
    r = subprocess.run([FLEXVI, "serve", "--db", os.path.join(tmp, "k.sqlite"), "--bind", "tcp://0.0.0.0:1",
                        "--curve-secret", secret], capture_output=True, text=True)
    assert r.returncode == 2 and "--curve-secret needs --authorized-keys" in r.stderr, r


def wait_job(client, job, timeout=300.0):
    return wait_state(client, job, ("done", "failed", "cancelled", "interrupted"), timeout)


def test_load_many_clients_with_calibrations(env):
    """20 clients, 1,000 requests in all (5 of them send 2 calibrations each), at once: every
    request answered with ok; every calibration recovers the rendered camera. Timing is
    bench/serve_load.py's (docs/benchmarks.md), not asserted here."""
    tmp, ctx = env["tmp"], env["ctx"]
    truth = json.load(open(os.path.join(tmp, "root", "set", "ground_truth.json")))
    server = Server(tmp, os.path.join(tmp, "load.sqlite"), free_port())
    client = Client(ctx, server.address)
    try:
        server.wait_ready(client)
        request = {"op": "calibrate", "kind": "camera", "device": "load/cam", "pattern": PATTERN,
                   "images": os.path.join(tmp, "root", "set", "*.png"), "options": {"std_dev_method": "covariance"}}
        # The device known before the load (a job, cancelled: no version), so that the
        # load's history requests read it: an unknown device's history is an error.
        known = client.call(**dict(request, approve=False))
        assert known["ok"] and client.call(op="cancel", job=known["job"])["ok"], known
        r = serve_load.run_load(ctx, server.address, clients=20, requests_per_client=50, calibrate_clients=5,
                                calibrations_per_client=2, calibrate_request=request, timeout=60)
        assert r["sent"] == 1000 and r["answered"] == 1000 and r["wrong"] == [], r["wrong"][:5]
        assert len(r["jobs"]) == 10 and len(set(r["jobs"])) == 10
        pings = sorted(r["ping_s"])
        print("load: 1000 requests in %.1f s; %d pings, median %.1f ms, p99 %.1f ms" % (
            r["seconds"], len(pings), 1000 * serve_load.percentile(pings, 50), 1000 * serve_load.percentile(pings, 99)))
        for job in r["jobs"]:
            done = wait_job(client, job)
            assert done["state"] == "done", done
            cam = intrinsics(done["calibration"]["result"])
            for k in ("fx", "fy", "cx", "cy"):
                assert abs(cam[k] - truth["intrinsics"][k]) < 5, (job, k, cam[k])
        hist = client.call(op="history", device="load/cam")
        assert len(hist["versions"]) == 10, hist
        assert server.proc.poll() is None
    finally:
        client.close()
        server.stop()


def test_sigterm_interrupts_running_jobs_and_exits_0(env):
    tmp, ctx = env["tmp"], env["ctx"]
    db = os.path.join(tmp, "term.sqlite")
    port = free_port()
    server = Server(tmp, db, port, "--workers", "1", "--shutdown-grace", "1")
    client = Client(ctx, server.address)
    try:
        server.wait_ready(client)
        quick = client.call(**camera_request(tmp, device="term/cam", std_dev_method="covariance"))["job"]
        assert wait_job(client, quick)["state"] == "done"
        long_job = client.call(**camera_request(tmp, device="term/cam", bootstrap_samples=100000))["job"]
        queued = client.call(**camera_request(tmp, device="term/cam"))["job"]
        wait_state(client, long_job, ("running",), timeout=60)
        t0 = time.monotonic()
        server.proc.send_signal(signal.SIGTERM)
        rc = server.proc.wait(60)
        took = time.monotonic() - t0
        assert rc == 0, (rc, server.log_text())
        log = server.log_text()
        assert "flexvi: SIGTERM: stopping; running jobs may finish for 1 s" in log, log
        assert "0 running jobs ended in the grace period, 1 interrupted, 1 queued jobs marked interrupted" in log, log
        print("SIGTERM with a job running: exit 0 after %.1f s" % took)
    finally:
        server.stop()
    con = sqlite3.connect(db)
    states = dict(con.execute("SELECT id, state FROM jobs"))
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    con.close()
    assert states == {quick: "done", long_job: "interrupted", queued: "interrupted"}, states
    # The next start has nothing left to mark, and keeps the finished version.
    server = Server(tmp, db, port)
    try:
        server.wait_ready(client)
        assert "0 unfinished jobs of an earlier run marked interrupted" in server.log_text()
        assert client.call(op="current", device="term/cam")["calibration"]["job"] == quick
    finally:
        client.close()
        server.stop()


@pytest.fixture
def small_disk(env):
    """A 3 MiB tmpfs (root only; skipped elsewhere)."""
    mount_point = os.path.join(env["tmp"], "small_disk")
    os.makedirs(mount_point, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", mount_point], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (%s): the full-disk test needs root" % r.stderr.strip())
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", "-l", mount_point])


def fill(path):
    """Writes to `path` until the disk is full."""
    with open(path, "wb") as f:
        try:
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        except OSError:
            pass


def test_full_disk_and_read_only_registry_give_clear_errors(env, small_disk):
    tmp, ctx = env["tmp"], env["ctx"]
    db = os.path.join(small_disk, "cell.sqlite")
    port = free_port()
    server = Server(tmp, db, port)
    client = Client(ctx, server.address)
    filler = os.path.join(small_disk, "filler")
    try:
        server.wait_ready(client)
        fill(filler)
        # A request that writes: an error reply naming the full disk; the service goes on.
        errors = []
        for _ in range(3):
            r = client.call(**camera_request(tmp, device="disk/cam", std_dev_method="covariance"))
            errors.append(r)
            if not r["ok"]:
                break
        assert errors[-1]["ok"] is False, errors
        assert "the disk holding the registry %s is full" % db in errors[-1]["error"], errors[-1]
        assert "\n" not in errors[-1]["error"]
        assert client.call(op="ping")["ok"] is True
        # Reads go on (`devices`: the device of a refused calibrate may not be in the registry).
        assert client.call(op="devices")["ok"] is True
        # Room again: served as before.
        os.remove(filler)
        for r in errors[:-1]:  # jobs accepted before the disk filled up
            wait_job(client, r["job"])
        job = client.call(**camera_request(tmp, device="disk/cam", std_dev_method="covariance"))
        assert job["ok"], job
        assert wait_job(client, job["job"])["state"] == "done"
        assert server.proc.poll() is None
    finally:
        client.close()
        server.stop()
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    con.close()
    # A registry on read-only media: one line, exit 2.
    r = subprocess.run(["mount", "-o", "remount,ro", small_disk], capture_output=True, text=True)
    assert r.returncode == 0, r
    r = subprocess.run([FLEXVI, "serve", "--bind", "tcp://127.0.0.1:%d" % free_port(), "--db", db],
                       capture_output=True, text=True, timeout=30)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "read-only" in lines[0] and db in lines[0], r


def test_python_client_calibration_lands_in_the_registry(env):
    tmp = env["tmp"]
    truth = json.load(open(os.path.join(tmp, "root", "set", "ground_truth.json")))
    db = os.path.join(tmp, "python.sqlite")
    server = Server(tmp, db, free_port())
    try:
        with service_client.Client(server.address, timeout=5.0) as c:
            deadline = time.monotonic() + 30
            while True:
                try:
                    c.ping()
                    break
                except service_client.ServiceError:
                    assert time.monotonic() < deadline and server.proc.poll() is None, server.log_text()
            job = c.calibrate(kind="camera", device="py/cam", images=os.path.join(tmp, "root", "set", "*.png"),
                              pattern=PATTERN, approve=True, options={"std_dev_method": "covariance"})
            done = c.wait(job, timeout=300)
            version = done["calibration"]["version"]
            assert c.current("py/cam")["version"] == version
            assert "camera_matrix" in c.export("py/cam", "opencv")
            with pytest.raises(service_client.ServiceError, match="no job 12345"):
                c.job(12345)
    finally:
        server.stop()
    # In the registry itself (read with sqlite3, not through the service).
    con = sqlite3.connect(db)
    row = con.execute("SELECT device, kind, result_json FROM calibrations WHERE id = ?", (version,)).fetchone()
    current = con.execute("SELECT current_id FROM devices WHERE device = 'py/cam'").fetchone()
    con.close()
    assert row[0] == "py/cam" and row[1] == "camera"
    cam = intrinsics(json.loads(row[2]))
    for k in ("fx", "fy", "cx", "cy"):
        assert abs(cam[k] - truth["intrinsics"][k]) < 5, (k, cam[k])
    assert current == (version,)


def test_config_file_and_the_packaged_example(env):
    tmp, ctx = env["tmp"], env["ctx"]
    port = free_port()
    conf = os.path.join(tmp, "serve.conf")
    with open(conf, "w") as f:
        f.write('# test\nbind = "tcp://127.0.0.1:%d"\ndb = "%s"\nimage-root = ["%s"]\nno-cache = true\n'
                'client-queue = 3\nworkers = 1\n' % (port, os.path.join(tmp, "conf.sqlite"), os.path.join(tmp, "root")))
    log_path = os.path.join(tmp, "conf.log")
    with open(log_path, "w") as log:
        proc = subprocess.Popen([FLEXVI, "serve", "--config", conf], stdout=log, stderr=subprocess.STDOUT)
    client = Client(ctx, "tcp://127.0.0.1:%d" % port)
    try:
        deadline = time.monotonic() + 30
        while True:
            assert proc.poll() is None, open(log_path).read()
            try:
                assert client.call(op="ping", timeout=1.0)["ok"]
                break
            except AssertionError:
                assert time.monotonic() < deadline
        # client-queue = 3 from the file: a burst of 50 gets busy replies.
        for i in range(50):
            client.sock.send_multipart([b"", json.dumps({"version": 1, "op": "ping", "id": "b%d" % i}).encode()])
        replies = [json.loads(client.sock.recv_multipart()[-1]) for _ in range(50) if client.sock.poll(10000)]
        assert len(replies) == 50 and any(r.get("busy") for r in replies)
        assert all("waiting, the limit (--client-queue)" in r["error"] for r in replies if r.get("busy"))
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(30) == 0
    finally:
        client.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert "flexvi: serving tcp://127.0.0.1:%d (registry %s" % (port, os.path.join(tmp, "conf.sqlite")) in open(
        log_path).read()
    # The packaged example parses (its paths overridden by the command line).
    example = os.path.join(SOURCE, "packaging", "flexvi-serve.conf")
    port = free_port()
    with open(log_path, "w") as log:
        proc = subprocess.Popen([FLEXVI, "serve", "--config", example, "--bind", "tcp://127.0.0.1:%d" % port,
                                 "--db", os.path.join(tmp, "example.sqlite"), "--image-root", os.path.join(tmp, "root"),
                                 "--cache", os.path.join(tmp, "cache")], stdout=log, stderr=subprocess.STDOUT)
    client = Client(ctx, "tcp://127.0.0.1:%d" % port)
    try:
        deadline = time.monotonic() + 30
        while True:
            assert proc.poll() is None, open(log_path).read()
            try:
                assert client.call(op="ping", timeout=1.0)["ok"]
                break
            except AssertionError:
                assert time.monotonic() < deadline
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(30) == 0
    finally:
        client.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    r = subprocess.run([FLEXVI, "serve", "--config", os.path.join(tmp, "absent.conf")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and r.stderr.startswith("flexvi: error:") and len(r.stderr.splitlines()) == 1, r


def test_systemd_unit_verifies_and_is_hardened(env):
    analyze = "/usr/bin/systemd-analyze"
    if not os.path.exists(analyze):
        pytest.skip("systemd-analyze is not installed (Debian's systemd): the unit is not checked")
    unit = open(os.path.join(SOURCE, "packaging", "flexvi.service")).read()
    assert "ExecStart=/usr/local/bin/flexvi serve --config /etc/flexvi/serve.conf" in unit
    path = os.path.join(env["tmp"], "flexvi.service")
    with open(path, "w") as f:  # the binary where this build has it
        f.write(unit.replace("/usr/local/bin/flexvi", os.path.abspath(FLEXVI)))
    r = subprocess.run([analyze, "verify", path], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stderr.strip() == "", r
    r = subprocess.run([analyze, "security", "--offline=yes", path], capture_output=True, text=True, timeout=120)
    level = [line for line in r.stdout.splitlines() if "Overall exposure level" in line]
    assert level, r
    exposure = float(level[0].split(":")[1].split()[0])
    print("systemd-analyze security: " + level[0].strip())
    assert exposure < 2.0, level[0]  # systemd's scale: 0 (locked down) to 10 (exposed)


@pytest.fixture
def simulated_camera():
    """Aravis' GigE Vision simulator on 127.0.0.1 showing rendered boards (flexvi_simulated_cameras,
    the camera of capture_test.sh: 640 x 480, fx 700, fy 698, cx 322, cy 236); skipped when it
    cannot run here."""
    simulator = os.environ.get("FLEXVI_SIMULATOR")
    if not simulator:
        pytest.skip("FLEXVI_SIMULATOR is not set (ctest sets it to flexvi_simulated_cameras)")
    proc = subprocess.Popen([simulator, "--views", "12", "FLEXVIPY"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().strip()
        if not line.startswith("ready "):
            pytest.skip("Aravis' camera simulator cannot run here: %s %s" % (line, proc.stderr.read()[:300]))
        yield line.split()[1]
    finally:
        proc.stdin.close()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_python_client_capture_job_against_the_simulator(env, simulated_camera):
    tmp = env["tmp"]
    db = os.path.join(tmp, "capture.sqlite")
    server = Server(tmp, db, free_port())
    out = os.path.join(tmp, "root", "py_capture")
    try:
        with service_client.Client(server.address, timeout=5.0) as c:
            deadline = time.monotonic() + 30
            while True:
                try:
                    c.ping()
                    break
                except service_client.ServiceError:
                    assert time.monotonic() < deadline and server.proc.poll() is None, server.log_text()
            with pytest.raises(service_client.ServiceError, match="'count' must be in"):
                c.capture(device="py/sim", camera=simulated_camera, count=0, pattern=PATTERN, out=out)
            job = c.capture(device="py/sim", camera=simulated_camera, count=12, pattern=PATTERN, out=out,
                            approve=True, capture={"exposure_us": 5000},
                            options={"std_dev_method": "covariance"})
            done = c.wait(job, timeout=300)
            cal = done["calibration"]
            assert done["kind"] == "camera" and cal["options"]["capture"]["camera"] == simulated_camera, done
            assert cal["options"]["capture"]["count"] == 12
            assert len(cal["inputs"]) == 12 and os.path.exists(os.path.join(out, "capture.json"))
            cam = intrinsics(cal["result"])
            # The simulator's rendered camera.
            for k, want in (("fx", 700.0), ("fy", 698.0), ("cx", 322.0), ("cy", 236.0)):
                assert abs(cam[k] - want) < 2.0, (k, cam[k])
            print("python capture job: fx %.2f fy %.2f cx %.2f cy %.2f (truth 700 698 322 236), rms %.3f px" % (
                cam["fx"], cam["fy"], cam["cx"], cam["cy"], cal["result"]["rms"]))
            assert c.current("py/sim")["version"] == cal["version"]
            assert "camera_matrix" in c.export("py/sim", "opencv")
    finally:
        server.stop()


def test_image_roots_hold_against_links_globs_lists_fifos(env):
    """Issue 24: nothing outside --image-root is read or named, however a request's path
    reaches it (a link, a glob through '..', a list's line), and a FIFO or device never
    holds a worker: it is refused at once and later jobs run."""
    tmp, ctx = env["tmp"], env["ctx"]
    root, outside = os.path.join(tmp, "root"), os.path.join(tmp, "outside")
    hostile = os.path.join(root, "hostile")
    os.makedirs(hostile, exist_ok=True)
    secret = "SECRET-CONTENT root:x:0:0:root:/root:/bin/bash"
    with open(os.path.join(outside, "passwd"), "w") as f:
        f.write(secret + "\n")
    with open(os.path.join(outside, "x.png"), "w") as f:
        f.write(secret)
    os.symlink(os.path.join(outside, "passwd"), os.path.join(hostile, "list.txt"))
    os.symlink("/proc/self/environ", os.path.join(hostile, "environ.txt"))
    os.symlink(os.path.join(outside, "passwd"), os.path.join(hostile, "poses.json"))
    os.symlink(outside, os.path.join(hostile, "elsewhere"))
    os.symlink("/dev/zero", os.path.join(hostile, "zero.json"))
    os.mkfifo(os.path.join(hostile, "fifo.json"))
    os.mkfifo(os.path.join(hostile, "fifo.txt"))
    device_inside = os.path.exists(os.path.join(root, "set", "zero.json"))
    if not device_inside:
        try:  # /dev/zero's device node, inside the root (needs CAP_MKNOD)
            os.mknod(os.path.join(root, "set", "zero.json"), 0o600 | stat.S_IFCHR, os.makedev(1, 5))
            device_inside = True
        except OSError:
            pass
    with open(os.path.join(hostile, "up.txt"), "w") as f:
        f.write("../../outside/x.png\n")
    with open(os.path.join(hostile, "absolute.txt"), "w") as f:
        f.write(os.path.join(outside, "x.png") + "\n")
    with open(os.path.join(hostile, "pairs.txt"), "w") as f:
        f.write("%s,%s\n" % (os.path.join(outside, "x.png"), os.path.join(root, "set", "view_000.png")))
        f.write("relative.png,%s\n" % os.path.join(root, "set", "view_001.png"))
    db = os.path.join(tmp, "roots.sqlite")
    server = Server(tmp, db, free_port())
    client = Client(ctx, server.address)
    env_marker = "PATH="  # what /proc/self/environ would show

    def refused(reply_or_job, expected, echoes_the_request=False):
        """`expected` in the reply; no content of a refused file, nothing outside the
        roots named (but what the request itself said)."""
        text = json.dumps(reply_or_job)
        assert expected in text, (expected, text)
        for leak in ("SECRET", env_marker, "/etc/", "/proc/"):
            assert leak not in text, (leak, text)
        if not echoes_the_request:
            assert outside not in text, text

    try:
        server.wait_ready(client)
        t0 = time.monotonic()
        jobs = []
        cases = [
            (dict(kind="camera", images=os.path.join(hostile, "list.txt"), pattern=PATTERN),
             "matches no image files inside the service's image roots"),
            (dict(kind="camera", images=os.path.join(hostile, "environ.txt"), pattern=PATTERN),
             "matches no image files inside the service's image roots"),
            (dict(kind="camera", images=os.path.join(hostile, "up.txt"), pattern=PATTERN),
             "names a file outside the service's image roots"),
            (dict(kind="camera", images=os.path.join(hostile, "absolute.txt"), pattern=PATTERN),
             "names a file outside the service's image roots"),
            (dict(kind="camera", images=os.path.join(hostile, "elsewhere", "*.png"), pattern=PATTERN),
             "matches no image files inside the service's image roots"),
            (dict(kind="camera", images=os.path.join(hostile, "fifo.txt"), pattern=PATTERN), "is a FIFO"),
            (dict(kind="handeye", poses=os.path.join(hostile, "fifo.json")), "is a FIFO"),
            (dict(kind="handeye", poses=os.path.join(hostile, "fifo.json")), "is a FIFO"),
            (dict(kind="handeye", poses=os.path.join(hostile, "zero.json")),
             "does not exist inside the service's image roots"),  # /dev/zero is outside: not even its type told
            (dict(kind="handeye", poses=os.path.join(hostile, "poses.json")), "does not exist inside the service's image roots"),
            (dict(kind="stereo", pairs=os.path.join(hostile, "pairs.txt"), pattern=PATTERN),
             "names a file outside the service's image roots"),
        ]
        if device_inside:
            cases.append((dict(kind="handeye", poses=os.path.join(root, "set", "zero.json")), "is a character device"))
        for request, expected in cases:
            sub = client.call(op="calibrate", device="roots/dev", **request)
            if not sub["ok"]:
                refused(sub, expected)
                continue
            jobs.append((sub["job"], expected))
        # Refused at arrival: a '..' anywhere, relative paths.
        for images in (root + "/*/../../outside/pass*", root + "/set/../../outside/x.png", "set/*.png",
                       root + "/set/.[.]/.[.]/outside/pass*", root + "/set/.*/outside/x.png",
                       root + "/set/\\.\\./\\.\\./outside/x.png"):
            sub = client.call(op="calibrate", device="roots/dev", kind="camera", images=images, pattern=PATTERN)
            assert not sub["ok"], sub
            refused(sub, "image", echoes_the_request=True)
        # After the FIFOs, both workers still run a real job.
        good = client.call(**camera_request(tmp, device="roots/good", std_dev_method="covariance"))["job"]
        for job, expected in jobs:
            r = wait_job(client, job, timeout=60)
            assert r["state"] == "failed", r
            refused(r, expected)
        assert wait_job(client, good, timeout=120)["state"] == "done"
        print("hostile paths: %d jobs failed without a leak, a good one done, in %.1f s" % (
            len(jobs), time.monotonic() - t0))
        history = client.call(op="history", device="roots/dev")
        refused(history, "")
    finally:
        client.close()
        server.stop()
    # The registry holds no secret either.
    con = sqlite3.connect(db)
    dump = "\n".join(con.iterdump())
    con.close()
    assert "SECRET" not in dump and env_marker not in dump


def test_sigterm_exits_within_the_grace_period_with_a_stuck_worker(env):
    """Issue 24: a worker that never returns (here: its registry write waits on a lock that
    another program holds) does not keep the service alive past --shutdown-grace; the next
    start marks its job interrupted."""
    tmp, ctx = env["tmp"], env["ctx"]
    db = os.path.join(tmp, "stuck.sqlite")
    port = free_port()
    server = Server(tmp, db, port, "--workers", "1", "--shutdown-grace", "2")
    client = Client(ctx, server.address)
    holder = None
    try:
        server.wait_ready(client)
        job = client.call(**camera_request(tmp, device="stuck/cam", bootstrap_samples=100000))["job"]
        wait_state(client, job, ("running",), timeout=60)
        queued = client.call(**camera_request(tmp, device="stuck/cam"))["job"]  # its marking waits too
        holder = sqlite3.connect(db, timeout=30, isolation_level=None)
        holder.execute("BEGIN EXCLUSIVE")  # every registry write of the service now waits
        t0 = time.monotonic()
        server.proc.send_signal(signal.SIGTERM)
        rc = server.proc.wait(30)
        took = time.monotonic() - t0
        log = server.log_text()
        assert rc == 0, (rc, log)
        assert took < 2 + 1.5, "exited %.1f s after SIGTERM with --shutdown-grace 2: %s" % (took, log)
        assert "1 jobs did not stop within the grace period: exiting without them" in log, log
        print("SIGTERM with a stuck worker: exit 0 after %.1f s (grace 2 s)" % took)
    finally:
        if holder is not None:
            holder.execute("ROLLBACK")
            holder.close()
        server.stop()
    server = Server(tmp, db, port)
    try:
        server.wait_ready(client)
        assert "2 unfinished jobs of an earlier run marked interrupted" in server.log_text()
        assert client.call(op="job", job=job)["state"] == "interrupted"
        assert client.call(op="job", job=queued)["state"] == "interrupted"
    finally:
        client.close()
        server.stop()


def test_devices_jobs_history_in_brief_and_option_names(env):
    """What the registry holds (`devices`, `jobs`), a misspelt device named as an error with
    the nearest known ones, `history` in brief and `version` whole, another kind's option
    name applied with a note and an unknown one listing the valid names."""
    tmp, ctx = env["tmp"], env["ctx"]
    db = os.path.join(tmp, "listing.sqlite")
    server = Server(tmp, db, free_port())
    client = Client(ctx, server.address)
    try:
        server.wait_ready(client)
        empty = client.call(op="history", device="cell1/cam1")
        assert empty["ok"] is False and "no device 'cell1/cam1' in the registry: it holds no device yet" \
            in empty["error"], empty
        assert client.call(op="devices") == {"ok": True, "devices": [], "id": Client.counter}

        # Another kind's name for the bootstrap's resamples: applied, with a note in the
        # reply and in the job's.
        sub = client.call(**camera_request(tmp, bootstrap=20, seed=2))
        assert sub["ok"], sub
        assert sub["notes"] == ["option 'bootstrap' is named 'bootstrap_samples' for kind camera (as "
                                "--bootstrap-samples): applied as 'bootstrap_samples'"], sub
        both = client.call(**camera_request(tmp, bootstrap=20, bootstrap_samples=20))
        assert both["ok"] is False and "are one option for kind camera: give 'bootstrap_samples' only" \
            in both["error"], both
        unknown = client.call(**camera_request(tmp, bootstrap_sample=20))
        assert unknown["ok"] is False, unknown
        assert "unknown option 'bootstrap_sample' for kind camera (did you mean 'bootstrap_samples'?)" \
            in unknown["error"], unknown
        for name in ("bootstrap_samples", "fix_k3", "outlier_sigmas", "std_dev_method", "detector"):
            assert name in unknown["error"], (name, unknown)
        # Hand-eye's name is `bootstrap`; `bootstrap_samples` is taken with a note. (Its
        # pose file is missing: the job fails when it runs, a failed job for `jobs`.)
        he = client.call(op="calibrate", kind="handeye", device="cell1/arm",
                         poses=os.path.join(tmp, "root", "no_poses.json"), options={"bootstrap_samples": 50})
        assert he["ok"] and he["notes"] == ["option 'bootstrap_samples' is named 'bootstrap' for kind handeye "
                                            "(as --bootstrap): applied as 'bootstrap'"], he
        he_unknown = client.call(op="calibrate", kind="handeye", device="cell1/arm",
                                 poses=os.path.join(tmp, "root", "no_poses.json"), options={"bootstrapp": 5})
        assert "unknown option 'bootstrapp' for kind handeye (did you mean 'bootstrap'?)" in he_unknown["error"]
        assert "allow_degenerate" in he_unknown["error"] and "method" in he_unknown["error"], he_unknown
        second = client.call(**dict(camera_request(tmp, device="cell1/cam2", std_dev_method="covariance"),
                                    approve=False))
        assert second["ok"] and "notes" not in second, second
        done = wait_state(client, sub["job"], ("done", "failed"))
        assert done["state"] == "done", done
        assert done["notes"] == sub["notes"], done
        assert done["calibration"]["options"]["bootstrap_samples"] == 20, done["calibration"]["options"]
        assert "bootstrap" not in done["calibration"]["options"]
        assert wait_state(client, he["job"], ("done", "failed"))["state"] == "failed"
        done2 = wait_state(client, second["job"], ("done", "failed"))
        assert done2["state"] == "done", done2
        v1, v2 = done["calibration"]["calibration"], done2["calibration"]["calibration"]
        # The registry's number is `calibration`; `version` repeats it for older clients.
        assert done["calibration"]["version"] == v1 and v1 != v2

        devices = client.call(op="devices")["devices"]
        assert devices == [
            {"device": "cell1/arm", "kind": "handeye", "current": None, "calibrations": 0, "latest": None, "jobs": 1},
            {"device": "cell1/cam1", "kind": "camera", "current": v1, "calibrations": 1, "latest": v1, "jobs": 1},
            {"device": "cell1/cam2", "kind": "camera", "current": None, "calibrations": 1, "latest": v2, "jobs": 1},
        ], devices

        jobs = client.call(op="jobs")
        assert jobs["ok"] and jobs["more"] is False and jobs["limit"] == 100, jobs
        assert [j["job"] for j in jobs["jobs"]] == [second["job"], he["job"], sub["job"]], jobs  # newest first
        by_id = {j["job"]: j for j in jobs["jobs"]}
        assert by_id[sub["job"]]["state"] == "done" and by_id[sub["job"]]["calibration"] == v1
        assert by_id[he["job"]]["state"] == "failed" and "no_poses.json" in by_id[he["job"]]["error"], by_id
        assert [j["job"] for j in client.call(op="jobs", state="failed")["jobs"]] == [he["job"]]
        assert [j["job"] for j in client.call(op="jobs", device="cell1/cam1")["jobs"]] == [sub["job"]]
        assert client.call(op="jobs", device="cell1/cam1", state="failed")["jobs"] == []
        page = client.call(op="jobs", limit=2)
        assert [j["job"] for j in page["jobs"]] == [second["job"], he["job"]] and page["more"] is True, page
        rest = client.call(op="jobs", limit=2, before=page["before"])
        assert [j["job"] for j in rest["jobs"]] == [sub["job"]] and rest["more"] is False, rest
        for bad, expected in [({"state": "finished"}, "unknown job state 'finished': queued, running, done, failed"),
                              ({"limit": 0}, "'limit' must be an integer in [1, 1000]"),
                              ({"limit": 1001}, "'limit' must be an integer in [1, 1000]"),
                              ({"device": "cell1/cma1"}, "no device 'cell1/cma1' in the registry")]:
            r = client.call(op="jobs", **bad)
            assert r["ok"] is False and expected in r["error"], (bad, r)

        # A misspelt device: an error naming the nearest known ones, for every op that
        # reads a device's versions.
        for op, fields in [("history", {}), ("current", {}), ("export", {"format": "json"}),
                           ("approve", {"calibration": v1})]:
            r = client.call(op=op, device="cell1/cma1", **fields)
            assert r["ok"] is False, (op, r)
            assert r["error"] == ("no device 'cell1/cma1' in the registry; the nearest known: 'cell1/cam1', "
                                  "'cell1/cam2', 'cell1/arm'; `devices` lists all 3"), (op, r)
        # A known device without versions is no error: an empty history.
        arm = client.call(op="history", device="cell1/arm")
        assert arm["ok"] and arm["versions"] == [] and arm["current"] is None, arm

        # history: each version in brief; current and version: whole.
        hist = client.call(op="history", device="cell1/cam1")
        whole = client.call(op="current", device="cell1/cam1")["calibration"]
        assert len(hist["versions"]) == 1, hist
        brief = hist["versions"][0]
        assert brief["calibration"] == brief["version"] == v1 and brief["current"] is True, brief
        assert brief["options"] == whole["options"]
        assert brief["inputs"] == {"count": 14, "bytes": sum(i["bytes"] for i in whole["inputs"])}, brief["inputs"]
        for key in ("rms", "camera_matrix", "distortion_coefficients", "image_width", "warnings"):
            assert brief["result"][key] == whole["result"][key], key
        assert brief["result"]["counts"] == {"views_used": 14, "views_rejected": 0}, brief["result"]
        brief_bytes, whole_bytes = (len(json.dumps(v, separators=(",", ":"))) for v in (brief, whole))
        print("one camera version: %d bytes in history, %d whole" % (brief_bytes, whole_bytes))
        assert brief_bytes < 3000 and whole_bytes > 4 * brief_bytes, (brief_bytes, whole_bytes)
        version = client.call(op="version", calibration=v2)
        assert version["ok"] and version["device"] == "cell1/cam2", version
        assert version["calibration"] == done2["calibration"], version
        assert client.call(op="version", calibration=v1, device="cell1/cam1")["calibration"] == whole
        wrong = client.call(op="version", calibration=v2, device="cell1/cam1")
        assert wrong["ok"] is False and "is of device 'cell1/cam2', not 'cell1/cam1'" in wrong["error"], wrong
        missing = client.call(op="version", calibration=v2 + 100)
        assert missing["ok"] is False and "no calibration version %d" % (v2 + 100) in missing["error"], missing
        assert "'calibration' is missing" in client.call(op="version")["error"]
        unknown_op = client.call(op="versions")
        assert "devices, current, history, version, approve or export" in unknown_op["error"], unknown_op

        # flexvi client: the new ops from a shell.
        out = client_cli("devices", "--server", server.address)
        assert out.returncode == 0 and [d["device"] for d in json.loads(out.stdout)["devices"]] == \
            ["cell1/arm", "cell1/cam1", "cell1/cam2"], out
        out = client_cli("history", "device=cell1/cma1", "--server", server.address)
        assert out.returncode == 2 and out.stderr.strip().startswith(
            "flexvi: error: no device 'cell1/cma1' in the registry; the nearest known: 'cell1/cam1'"), out
    finally:
        client.close()
        server.stop()
