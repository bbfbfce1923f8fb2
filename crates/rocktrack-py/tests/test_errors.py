"""A panic is a RuntimeError, never a crash; computation releases the GIL; images decode as
the CLI decodes them; help() reads well."""

import threading
import time

import cv2
import numpy as np
import pytest

import rocktrack
from rocktrack import _rocktrack


def test_a_panic_becomes_runtime_error():
    with pytest.raises(RuntimeError, match="deliberate panic") as e:
        _rocktrack._panic_for_test()
    assert "a bug in rocktrack" in str(e.value)
    # The interpreter and the library keep working afterwards.
    assert len(rocktrack.detect(np.zeros((16, 16), np.uint8), "shape")) == 0


def test_computation_releases_the_gil():
    big = (np.random.default_rng(0).random((960, 1280, 3)) * 255).astype(np.uint8)
    done = threading.Event()

    def work():
        for _ in range(3):
            rocktrack.saliency_maps(big, threads=1)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    t0 = time.perf_counter()
    while not done.is_set():
        ticks += 1  # pure-Python work: runs only while the worker has released the GIL
    elapsed = time.perf_counter() - t0
    t.join()
    # Holding the GIL through the computation would starve this loop (a few hundred ticks at
    # most); released, it spins freely.
    assert ticks > 10_000, (ticks, elapsed)


def test_read_image_as_decoded(tmp_path):
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "c.png"), rgb[:, :, ::-1])
    got = rocktrack.read_image(tmp_path / "c.png")
    assert got.dtype == np.uint8 and got.shape == (20, 30, 3)
    np.testing.assert_array_equal(got, rgb)
    grey16 = rng.integers(0, 65536, (12, 9), dtype=np.uint16)
    cv2.imwrite(str(tmp_path / "g16.png"), grey16)
    got = rocktrack.read_image(str(tmp_path / "g16.png"))
    assert got.dtype == np.uint16
    np.testing.assert_array_equal(got, grey16)
    # A 16-bit file holding 8-bit values (multiples of 257) is an 8-bit image.
    cv2.imwrite(str(tmp_path / "g8in16.png"), rgb[:, :, 0].astype(np.uint16) * 257)
    got = rocktrack.read_image(tmp_path / "g8in16.png")
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got, rgb[:, :, 0])
    # A decoded 16-bit image detects exactly as the file does in the CLI's decoder.
    np.testing.assert_array_equal(
        rocktrack.detect(got, "shape").bbox, rocktrack.detect(rgb[:, :, 0], "shape").bbox
    )


def test_read_image_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        rocktrack.read_image(tmp_path / "missing.png")
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    with pytest.raises(ValueError, match="junk.png"):
        rocktrack.read_image(tmp_path / "junk.png")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(ValueError, match="empty"):
        rocktrack.read_image(tmp_path / "empty.png")
    cv2.imwrite(str(tmp_path / "big.png"), np.zeros((40, 40), np.uint8))
    with pytest.raises(ValueError, match="big.png"):
        rocktrack.read_image(tmp_path / "big.png", max_pixels=100)


def test_every_public_name_is_documented():
    for name in rocktrack.__all__:
        obj = getattr(rocktrack, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
    assert rocktrack.__doc__ and "rocktrack" in rocktrack.__doc__
    assert rocktrack.__version__
