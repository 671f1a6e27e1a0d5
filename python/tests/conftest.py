"""Shared fixtures: the built command line (FLEXVI_BIN, set by ctest), a synthetic camera
set it renders, and the real captures in ../shared/data (tests on them skip without it)."""
import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("FLEXVI_SOURCE", os.path.dirname(os.path.dirname(HERE)))
if not os.environ.get("PYTHONPATH"):  # run by hand from the source tree: the build's module
    sys.path.insert(0, os.path.join(SOURCE, "build", "python"))

import flexvi  # noqa: E402

PATTERN = "chessboard:9x7:20"
SHARED = os.environ.get("FLEXVI_SHARED_DATA", os.path.join(SOURCE, "..", "shared", "data"))
STEREO = os.path.join(SHARED, "stereo-chessboard-9x7")
HANDEYE_POSES = os.path.join(SHARED, "handeye", "srm-2013-11-14-1210.json")


def cli_binary():
    path = os.environ.get("FLEXVI_BIN", os.path.join(SOURCE, "build", "bin", "flexvi"))
    if not os.path.exists(path):
        pytest.skip("the flexvi binary is not built (set FLEXVI_BIN)")
    return path


def run_cli(*args, check=True):
    """Runs the command line; returns (returncode, stdout, stderr)."""
    p = subprocess.run([cli_binary(), *map(str, args)], capture_output=True, text=True, timeout=900)
    if check and p.returncode != 0:
        raise AssertionError(f"flexvi {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def cli_json(*args):
    return json.loads(run_cli(*args)[1])


@pytest.fixture(scope="session")
def synth_set(tmp_path_factory):
    """14 rendered views of the example camera (seed 3), as in apps/flexvi/cli_test.sh."""
    folder = tmp_path_factory.mktemp("synth") / "set"
    run_cli("synth", "camera", "--out", folder, "--views", 14, "--seed", 3)
    truth = json.load(open(folder / "ground_truth.json"))
    return folder, truth


def require_real_data():
    if not os.path.isdir(STEREO) or not os.path.exists(HANDEYE_POSES):
        pytest.skip(f"real captures not found in {SHARED} (tests on real data skipped)")
