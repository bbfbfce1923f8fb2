"""Synthetic sequences: identical to `rocktrack synth`'s files, deterministic, errors."""

import numpy as np
import pytest

import rocktrack
from conftest import mot_rows


def test_synth_equals_cli_files(lab_dir, lab_frames):
    seq = rocktrack.synth("lab", frames=6, seed=3)
    assert len(seq) == 6 and seq.preset == "lab" and seq.seed == 3
    pairs = list(seq)
    assert len(pairs) == 6
    for (image, _), png in zip(pairs, lab_frames):
        assert image.dtype == np.uint8 and image.shape == (480, 640, 3)
        np.testing.assert_array_equal(image, png)
    gt = np.vstack([g for _, g in pairs])
    np.testing.assert_array_equal(gt, mot_rows(lab_dir / "gt" / "gt.txt")[:, :6])
    # Random access equals iteration; iterating again renders the same frames.
    np.testing.assert_array_equal(seq.frame(2)[0], pairs[2][0])
    np.testing.assert_array_equal(seq[-1][0], pairs[5][0])
    assert len(list(seq)) == 6
    with pytest.raises(IndexError):
        seq[6]


def test_synth_is_deterministic_in_the_seed():
    a = rocktrack.synth("seeker", frames=2, seed=5).frame(1)[0]
    b = rocktrack.synth("seeker", frames=2, seed=5).frame(1)[0]
    c = rocktrack.synth("seeker", frames=2, seed=6).frame(1)[0]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.shape == (384, 512, 3)


def test_synth_overrides_and_errors():
    small = rocktrack.synth("pangu", frames=1, overrides={"image": {"width": 128, "height": 96}})
    assert small.frame(0)[0].shape == (96, 128, 3)
    with pytest.raises(ValueError, match="preset"):
        rocktrack.synth("mars")
    with pytest.raises(ValueError, match="54 frames"):
        rocktrack.synth("seeker", frames=55)
    with pytest.raises(ValueError, match="out of range"):
        rocktrack.synth("seeker", frames=2).frame(2)
    with pytest.raises(rocktrack.ConfigError, match="not_a_key"):
        rocktrack.synth("lab", overrides={"not_a_key": 1})
