"""A client of `flexvi serve` (docs/service.md) in plain Python: needs only pyzmq (Debian's
python3-zmq), not the compiled flexvi module, so a cell's scripts can use it anywhere.

    from flexvi.service_client import Client
    with Client("tcp://127.0.0.1:5555") as c:
        job = c.calibrate(kind="camera", device="cell1/cam1", images="/srv/shots/*.png",
                          pattern="chessboard:9x7:20", approve=True)
        done = c.wait(job)              # the `job` reply once done; ServiceError otherwise
        print(done["calibration"]["result"]["camera_matrix"][0][0])   # fx
        # Capture 12 views from a GigE Vision camera, then calibrate them, as one job:
        job = c.capture(device="cell1/cam1", camera="Aravis-Fake-GV01", count=12,
                        pattern="chessboard:9x7:20", out="/srv/shots/cam1_0001")

With CURVE (a service started with --curve-secret): Client(address, server_key="server.key",
curve_secret="client.key_secret"). A `busy` reply is retried after its retry hint.
"""
import itertools
import json
import os
import time

import zmq

PROTOCOL_VERSION = 1


class ServiceError(RuntimeError):
    """A reply with ok false (its `error` text), or no reply in time."""

    def __init__(self, message, reply=None):
        super().__init__(message)
        self.reply = reply


def _key_file_field(path, field):
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith(field) and "=" in line:
                return line.split("=", 1)[1].strip()
    raise ServiceError("%s has no '%s = ' line: not a flexvi key file (flexvi keygen)" % (path, field))


class Client:
    _ids = itertools.count(1)

    def __init__(self, address="tcp://127.0.0.1:5555", timeout=30.0, server_key=None, curve_secret=None,
                 context=None):
        if (server_key is None) != (curve_secret is None):
            raise ServiceError("server_key and curve_secret go together")
        self.address = address
        self.timeout = timeout
        self._own_context = context is None
        self._context = context or zmq.Context()
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        if server_key is not None:
            self._socket.curve_serverkey = _key_file_field(server_key, "public-key").encode()
            self._socket.curve_publickey = _key_file_field(curve_secret, "public-key").encode()
            self._socket.curve_secretkey = _key_file_field(curve_secret, "secret-key").encode()
        self._socket.connect(address)

    def close(self):
        self._socket.close()
        if self._own_context:
            self._context.term()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def request(self, op, timeout=None, **fields):
        """Sends one request and returns its reply (a dict), whatever its `ok`."""
        request_id = "py%d-%d" % (os.getpid(), next(Client._ids))
        message = dict(fields, version=PROTOCOL_VERSION, op=op, id=request_id)
        timeout = self.timeout if timeout is None else timeout
        # A DEALER whose handshake was refused (CURVE) has no peer: even the send would wait.
        self._socket.setsockopt(zmq.SNDTIMEO, max(1, int(timeout * 1000)))
        try:
            self._socket.send_multipart([b"", json.dumps(message).encode()])
        except zmq.Again:
            raise ServiceError("no reply from %s within %g s: is flexvi serve running there (and, with CURVE, "
                               "is this client's key authorized)?" % (self.address, timeout))
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not self._socket.poll(int(left * 1000)):
                raise ServiceError("no reply from %s within %g s: is flexvi serve running there (and, with CURVE, "
                                   "is this client's key authorized)?" % (self.address, timeout))
            reply = json.loads(self._socket.recv_multipart()[-1])
            if reply.get("id") == request_id:  # replies to earlier, timed-out requests are skipped
                return reply

    def call(self, op, retries=10, **fields):
        """A request whose reply must be ok: returns it, retries `busy` replies after their
        hint, raises ServiceError with the service's error text otherwise."""
        for _ in range(retries + 1):
            reply = self.request(op, **fields)
            if reply.get("ok"):
                return reply
            if not reply.get("busy"):
                break
            time.sleep(reply.get("retry_after_ms", 200) / 1000.0)
        raise ServiceError(reply.get("error", "the service refused the request"), reply)

    def ping(self):
        return self.call("ping")

    def calibrate(self, **fields):
        """Queues a calibration (kind, device, images or poses, pattern, options, approve);
        returns its job id."""
        return self.call("calibrate", **fields)["job"]

    def capture(self, **fields):
        """Queues a capture, then a calibration of what was captured, as one job (device,
        camera or stereo=[left, right], count, pattern, out, capture settings, options,
        approve; docs/service.md); returns its job id."""
        return self.call("capture", **fields)["job"]

    def job(self, job):
        return self.call("job", job=job)

    def wait(self, job, timeout=600.0, poll=0.2):
        """Polls until the job finishes; returns its reply when done, raises ServiceError
        (with the job's error) when it failed, was cancelled or interrupted."""
        deadline = time.monotonic() + timeout
        while True:
            reply = self.job(job)
            if reply["state"] == "done":
                return reply
            if reply["state"] not in ("queued", "running"):
                raise ServiceError("job %d %s%s" % (job, reply["state"],
                                                    ": " + reply["error"] if "error" in reply else ""), reply)
            if time.monotonic() > deadline:
                raise ServiceError("job %d still %s after %g s" % (job, reply["state"], timeout), reply)
            time.sleep(poll)

    def cancel(self, job):
        return self.call("cancel", job=job)

    def jobs(self, device=None, state=None, before=None, limit=None):
        """Recent jobs, newest first (docs/service.md `jobs`): a list of dicts with job, kind,
        device, state, calibration; filtered by device and state, older than job id `before`,
        at most `limit` (default 100, at most 1000). Returns (jobs, more): `more` says older
        matching jobs were left out."""
        fields = {k: v for k, v in (("device", device), ("state", state), ("before", before), ("limit", limit))
                  if v is not None}
        reply = self.call("jobs", **fields)
        return reply["jobs"], reply["more"]

    def devices(self):
        """Every device the registry knows, with its current version (docs/service.md `devices`)."""
        return self.call("devices")["devices"]

    def version(self, calibration, device=None):
        """A calibration version whole, by its number (history lists them); with `device`, it
        must be that device's (docs/service.md `version`)."""
        fields = {"calibration": calibration}
        if device is not None:
            fields["device"] = device
        return self.call("version", **fields)["calibration"]

    def current(self, device):
        return self.call("current", device=device)["calibration"]

    def history(self, device):
        return self.call("history", device=device)["versions"]

    def approve(self, device, calibration):
        return self.call("approve", device=device, calibration=calibration)

    def export(self, device, format, calibration=None, camera=None):
        """The text of a version (the current one unless `calibration` is given) as format
        opencv, ros or json; a stereo version's ROS camera_info needs camera "left" or
        "right"."""
        fields = {"device": device, "format": format}
        if calibration is not None:
            fields["calibration"] = calibration
        if camera is not None:
            fields["camera"] = camera
        return self.call("export", **fields)["text"]
