"""Contours, moments, Hu invariants and shape distances against OpenCV on generated masks."""

import cv2
import numpy as np
import pytest

import rocktrack


def blob_mask(seed, h=48, w=64):
    """Random rectangles and discs, some with holes and islands in the holes."""
    rng = np.random.default_rng(seed)
    m = np.zeros((h, w), np.uint8)
    for _ in range(rng.integers(1, 7)):
        y, x = rng.integers(0, h), rng.integers(0, w)
        if rng.random() < 0.5:
            cv2.circle(m, (int(x), int(y)), int(rng.integers(2, 12)), 1, -1)
        else:
            cv2.rectangle(m, (int(x), int(y)), (int(x + rng.integers(1, 20)), int(y + rng.integers(1, 20))), 1, -1)
    for _ in range(rng.integers(0, 4)):
        y, x = rng.integers(0, h), rng.integers(0, w)
        cv2.circle(m, (int(x), int(y)), int(rng.integers(1, 5)), 0, -1)
        if rng.random() < 0.5:
            m[y, x] = 1
    m[rng.random((h, w)) < 0.02] ^= 1
    return m


MODES = {
    "external": cv2.RETR_EXTERNAL,
    "list": cv2.RETR_LIST,
    "ccomp": cv2.RETR_CCOMP,
    "tree": cv2.RETR_TREE,
}
METHODS = {"none": cv2.CHAIN_APPROX_NONE, "simple": cv2.CHAIN_APPROX_SIMPLE}


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("method", list(METHODS))
def test_contours_equal_opencv(seed, mode, method):
    m = blob_mask(seed)
    ours, our_h = rocktrack.contours(m, mode, method)
    theirs, their_h = cv2.findContours(m.copy(), MODES[mode], METHODS[method])
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs):
        assert a.dtype == np.int32 and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    if their_h is None:
        assert our_h is None
    else:
        np.testing.assert_array_equal(our_h, their_h)
    # OpenCV's integer constants are accepted too, and any non-zero value is foreground.
    again, _ = rocktrack.contours((m * 7).astype(np.int16), MODES[mode], METHODS[method])
    assert all(np.array_equal(a, b) for a, b in zip(again, ours))


def test_contours_of_bool_and_non_contiguous_masks():
    m = blob_mask(3)
    ref, _ = rocktrack.contours(m)
    view = np.repeat(m, 2, axis=1)[:, ::2]
    assert not view.flags["C_CONTIGUOUS"]
    for variant in (m.astype(bool), view, np.asfortranarray(m)):
        got, _ = rocktrack.contours(variant)
        assert all(np.array_equal(a, b) for a, b in zip(got, ref))
    empty, h = rocktrack.contours(np.zeros((5, 5), np.uint8))
    assert empty == () and h is None


@pytest.mark.parametrize("seed", range(12))
def test_moments_and_hu_equal_opencv(seed):
    m = blob_mask(seed)
    # Raster moments of the mask (binaryImage=True).
    theirs = cv2.moments(m, binaryImage=True)
    ours = rocktrack.moments(m)
    for k, v in theirs.items():
        assert ours[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    np.testing.assert_allclose(
        rocktrack.hu_moments(m), cv2.HuMoments(theirs).ravel(), rtol=1e-10, atol=1e-300
    )
    # Polygon moments of each contour (int32 and float32 points).
    cs, _ = cv2.findContours(m.copy(), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    for c in cs:
        for pts in (c, c.reshape(-1, 2), c.astype(np.float32)):
            theirs = cv2.moments(pts)
            ours = rocktrack.moments(pts)
            for k, v in theirs.items():
                assert ours[k] == pytest.approx(v, rel=1e-12, abs=1e-9), k
            np.testing.assert_allclose(
                rocktrack.hu_moments(pts), cv2.HuMoments(theirs).ravel(), rtol=1e-9, atol=1e-14
            )


@pytest.mark.parametrize("seed", range(8))
def test_match_shapes_equals_opencv(seed):
    cs, _ = cv2.findContours(blob_mask(seed), cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
    cs2, _ = cv2.findContours(blob_mask(seed + 100), cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
    for a in cs[:4]:
        for b in cs2[:4]:
            for name, method in (("i1", cv2.CONTOURS_MATCH_I1), ("i2", cv2.CONTOURS_MATCH_I2), ("i3", cv2.CONTOURS_MATCH_I3)):
                theirs = cv2.matchShapes(a, b, method, 0)
                assert rocktrack.match_shapes(a, b, name) == pytest.approx(theirs, rel=1e-9, abs=1e-12)
                assert rocktrack.match_shapes(a, b, method) == rocktrack.match_shapes(a, b, name)
    # Hu vectors are accepted directly.
    a, b = cs[0], cs2[0]
    assert rocktrack.match_shapes(rocktrack.hu_moments(a), rocktrack.hu_moments(b)) == rocktrack.match_shapes(a, b)


def test_degenerate_shapes_follow_opencv4_by_default():
    point = np.array([[[3, 3]]], np.int32)
    square = np.array([[[0, 0]], [[0, 9]], [[9, 9]], [[9, 0]]], np.int32)
    assert rocktrack.match_shapes(point, square) == cv2.matchShapes(point, square, cv2.CONTOURS_MATCH_I1, 0)
    assert rocktrack.match_shapes(point, square, degenerate="open_cv2") == 0.0


def test_shape_argument_errors():
    m = blob_mask(1)
    with pytest.raises(ValueError, match="mode"):
        rocktrack.contours(m, "bogus")
    with pytest.raises(ValueError, match="mode"):
        rocktrack.contours(m, 7)
    with pytest.raises(ValueError, match="method"):
        rocktrack.contours(m, "tree", "fancy")
    with pytest.raises(ValueError, match="2-D"):
        rocktrack.contours(np.zeros((2, 3, 4), np.uint8))
    with pytest.raises(ValueError, match="numeric or bool"):
        rocktrack.contours("mask")
    with pytest.raises(ValueError, match="method"):
        rocktrack.match_shapes(m, m, "i9")
    with pytest.raises(ValueError, match="degenerate"):
        rocktrack.match_shapes(m, m, degenerate="opencv9")
    with pytest.raises(ValueError, match="2-D"):
        rocktrack.hu_moments(np.zeros(5, np.uint8))
