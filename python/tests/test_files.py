"""Issue 24: the Python module reads only regular files, bounded in size, as the command line
does: a FIFO or a device is refused at once (never blocks), a sparse huge file by its size."""
import os
import threading

import pytest

import flexvi


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "poses.json"
    os.mkfifo(path)
    yield path
    # A reader blocked on the FIFO (the bug) is let go, so the test fails instead of hanging.
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
    except OSError:
        pass


def refused_at_once(call, expected):
    outcome = {}

    def run():
        try:
            call()
            outcome["error"] = "no error"
        except flexvi.Error as e:
            outcome["error"] = str(e)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(20)
    assert not t.is_alive(), "the call blocks"
    assert expected in outcome["error"], outcome["error"]


@pytest.mark.parametrize("reader", ["read_poses", "read_camera", "read_stereo", "read_robot_poses",
                                    "read_handeye", "read_detections", "read_point_pairs"])
def test_fifo_and_devices_are_refused_at_once(fifo, reader):
    refused_at_once(lambda: getattr(flexvi, reader)(str(fifo)), "is a FIFO, not a regular file")
    refused_at_once(lambda: getattr(flexvi, reader)("/dev/zero"), "is a character device, not a regular file")


def test_huge_files_are_refused_by_their_size(tmp_path):
    huge = tmp_path / "camera.yaml"
    with open(huge, "wb") as f:
        f.truncate(3 << 30)  # sparse: no disk used
    refused_at_once(lambda: flexvi.read_camera(str(huge)), "holds 3.0 GiB, more than the 1.0 MiB allowed")
    refused_at_once(lambda: flexvi.read_poses(str(huge)), "more than the 64.0 MiB allowed for a pose file")


def test_fifo_among_images_is_refused(tmp_path):
    images = tmp_path / "images.txt"
    os.mkfifo(tmp_path / "a.png")
    images.write_text("a.png\n")
    refused_at_once(lambda: flexvi.detect(str(images), "chessboard:9x7:20"), "names 'a.png', which is a FIFO")
