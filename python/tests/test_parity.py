"""One operation, three front ends (issue 22): the same synthetic images and options through
the command line (`--json`), Python (`to_json()`) and the service (`job` ->
`calibration.result`) give the same JSON object, key for key and number for number. The
options are the table's (src/flexvi/ops/): the command line's flags, Python's keywords and
the service's `options` carry the same names. One thread everywhere (the service's
--job-threads 1): the numbers are then the same to the last bit."""
import json
import os
import socket
import subprocess
import time

import pytest

import flexvi
from conftest import PATTERN, cli_binary, cli_json

# Not the defaults, so that a front end that dropped or renamed one would differ.
OPTIONS = {"bootstrap_samples": 20, "seed": 7, "outlier_sigmas": 4.0, "uncertainty_distance": [400.0],
           "fix_k3": True, "opencv_corners": True}


def flags(options):
    out = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            out.append(flag)
        elif isinstance(value, list):
            out += [flag, ",".join(repr(v) for v in value)]
        else:
            out += [flag, str(value)]
    return out


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def service_result(tmp, images, options):
    service_client = pytest.importorskip("flexvi.service_client")  # needs pyzmq
    address = "tcp://127.0.0.1:%d" % free_port()
    log = open(os.path.join(tmp, "serve.log"), "w")
    server = subprocess.Popen([cli_binary(), "serve", "--bind", address, "--db", os.path.join(tmp, "cell.sqlite"),
                               "--image-root", os.path.dirname(os.path.dirname(images)), "--no-cache",
                               "--job-threads", "1", "--workers", "1"], stdout=log, stderr=subprocess.STDOUT)
    try:
        with service_client.Client(address, timeout=10) as client:
            deadline = time.monotonic() + 30
            while True:
                assert server.poll() is None, open(log.name).read()
                try:
                    client.ping()
                    break
                except service_client.ServiceError:
                    assert time.monotonic() < deadline, "flexvi serve did not answer"
            job = client.calibrate(kind="camera", device="parity/cam", images=images, pattern=PATTERN,
                                   options=options)
            return client.wait(job, timeout=600)["calibration"]["result"]
    finally:
        server.terminate()
        server.wait(10)
        log.close()


def test_calibrate_camera_is_one_json_object_on_every_front_end(synth_set, tmp_path):
    folder, _ = synth_set
    images = str(folder / "*.png")
    cli = cli_json("calibrate", "camera", "--images", images, "--pattern", PATTERN, "-o", tmp_path / "c.yaml",
                   "--no-cache", "--threads", "1", "--json", *flags(OPTIONS))
    py = json.loads(flexvi.calibrate_camera(images, PATTERN, no_cache=True, threads=1, **OPTIONS).to_json())
    service = service_result(str(tmp_path), images, OPTIONS)
    # What every front end shows: the residuals of each corner and the uncertainty maps too.
    assert "projection_uncertainty" in cli and "corners" in cli["views_used"][0]
    assert "requested" in [m["label"] for m in cli["projection_uncertainty"]["maps"]]
    assert cli["std_dev_method"].startswith("bootstrap over views (20 resamples of 14 views, seed 7")
    for name, other in (("python", py), ("service", service)):
        assert sorted(other) == sorted(cli), (name, set(other) ^ set(cli))
        for key in cli:
            assert other[key] == cli[key], (name, key)
