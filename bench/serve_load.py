"""Load on `flexvi serve` (docs/service.md): many clients at once, each sending requests
one after another (ping, history, job) mixed with calibration jobs; measures the latency
of ping under that load. The suite's load test (apps/flexvi/serve_test.py) runs
`run_load` and checks only that every request is answered correctly; this script's main
starts a service on 127.0.0.1 and prints the figures for docs/benchmarks.md:

    /usr/bin/python3 bench/serve_load.py --flexvi build/bin/flexvi --clients 20 --requests 100
"""
import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import threading
import time

import zmq


def run_load(context, address, clients, requests_per_client, calibrate_clients, calibrations_per_client,
             calibrate_request, timeout=120.0):
    """`clients` threads, one DEALER each, send `requests_per_client` requests each, one at a
    time; the first `calibrate_clients` of them spread `calibrations_per_client` calibrate
    requests over theirs. Returns {"sent", "answered", "wrong": [...], "ping_s": [...],
    "jobs": [...], "seconds"}. A reply is right when it carries the request's id and ok
    true (a busy refusal is wrong here: the load stays under the limits)."""
    lock = threading.Lock()
    out = {"sent": 0, "answered": 0, "wrong": [], "ping_s": [], "jobs": []}

    def worker(c):
        sock = context.socket(zmq.DEALER)
        sock.setsockopt(zmq.LINGER, 0)
        sock.connect(address)
        jobs, pings, wrong = [], [], []
        sent = answered = 0
        n_cal = calibrations_per_client if c < calibrate_clients else 0
        cal_at = set(int((k + 0.5) * requests_per_client / n_cal) for k in range(n_cal)) if n_cal else set()
        try:
            for i in range(requests_per_client):
                if i in cal_at:
                    request = dict(calibrate_request)
                elif i % 4 == 1:
                    request = {"op": "history", "device": calibrate_request["device"]}
                elif i % 4 == 3 and jobs:
                    request = {"op": "job", "job": jobs[i % len(jobs)]}
                else:
                    request = {"op": "ping"}
                request.update(version=1, id="%d-%d" % (c, i))
                t0 = time.monotonic()
                sock.send_multipart([b"", json.dumps(request).encode()])
                sent += 1
                reply = None
                deadline = t0 + timeout
                while reply is None:
                    left = deadline - time.monotonic()
                    if left <= 0 or not sock.poll(int(left * 1000)):
                        break
                    r = json.loads(sock.recv_multipart()[-1])
                    if r.get("id") == request["id"]:
                        reply = r
                dt = time.monotonic() - t0
                if reply is None:
                    wrong.append((request["id"], request["op"], "no reply within %.0f s" % timeout))
                    continue
                answered += 1
                if reply.get("ok") is not True:
                    wrong.append((request["id"], request["op"], reply.get("error")))
                    continue
                if request["op"] == "ping":
                    pings.append(dt)
                elif request["op"] == "calibrate":
                    jobs.append(reply["job"])
        finally:
            sock.close()
            with lock:
                out["sent"] += sent
                out["answered"] += answered
                out["wrong"] += wrong
                out["ping_s"] += pings
                out["jobs"] += jobs

    t0 = time.monotonic()
    threads = [threading.Thread(target=worker, args=(c,)) for c in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    out["seconds"] = time.monotonic() - t0
    return out


def percentile(values, p):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p / 100.0 * (len(values) - 1))))]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--flexvi", default="build/bin/flexvi")
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--requests", type=int, default=100, help="requests per client")
    parser.add_argument("--calibrate-clients", type=int, default=5)
    parser.add_argument("--calibrations", type=int, default=2, help="calibrate requests per calibrating client")
    parser.add_argument("--views", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="flexvi_serve_bench_") as tmp:
        root = os.path.join(tmp, "root")
        os.makedirs(root)
        subprocess.run([args.flexvi, "synth", "camera", "--out", os.path.join(root, "set"), "--views",
                        str(args.views), "--seed", "3"], check=True, stdout=subprocess.DEVNULL)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        address = "tcp://127.0.0.1:%d" % port
        log = open(os.path.join(tmp, "serve.log"), "w")
        server = subprocess.Popen([args.flexvi, "serve", "--bind", address, "--db", os.path.join(tmp, "b.sqlite"),
                                   "--image-root", root, "--no-cache", "--workers", str(args.workers),
                                   "--job-threads", "1"], stdout=log, stderr=subprocess.STDOUT)
        context = zmq.Context()
        try:
            probe = context.socket(zmq.DEALER)
            probe.setsockopt(zmq.LINGER, 0)
            probe.connect(address)
            probe.send_multipart([b"", b'{"version": 1, "op": "ping"}'])
            assert probe.poll(30000), "flexvi serve did not start"
            probe.recv_multipart()
            # Idle pings first: the baseline.
            idle = []
            for _ in range(200):
                t0 = time.monotonic()
                probe.send_multipart([b"", b'{"version": 1, "op": "ping"}'])
                probe.poll(10000)
                probe.recv_multipart()
                idle.append(time.monotonic() - t0)
            probe.close()
            request = {"op": "calibrate", "kind": "camera", "device": "bench/cam", "pattern": "chessboard:9x7:20",
                       "images": os.path.join(root, "set", "*.png"), "options": {"std_dev_method": "covariance"}}
            r = run_load(context, address, args.clients, args.requests, args.calibrate_clients, args.calibrations,
                         request)
        finally:
            server.terminate()
            server.wait(60)
            context.destroy(linger=0)
        print("machine: %s, %d cores, %s; python %s, pyzmq %s, libzmq %s" % (
            platform.processor() or platform.machine(), os.cpu_count(), platform.platform(), platform.python_version(),
            zmq.pyzmq_version(), zmq.zmq_version()))
        print("idle: 200 pings, median %.2f ms, p99 %.2f ms" % (1000 * percentile(idle, 50), 1000 * percentile(idle, 99)))
        print("load: %d clients, %d requests sent, %d answered, %d wrong, %d calibrations queued, %.1f s" % (
            args.clients, r["sent"], r["answered"], len(r["wrong"]), len(r["jobs"]), r["seconds"]))
        print("ping under load: %d pings, median %.2f ms, p99 %.2f ms, max %.2f ms" % (
            len(r["ping_s"]), 1000 * percentile(r["ping_s"], 50), 1000 * percentile(r["ping_s"], 99),
            1000 * max(r["ping_s"])))
        return 0 if not r["wrong"] and r["answered"] == r["sent"] else 1


if __name__ == "__main__":
    sys.exit(main())
