"""Detection: every input layout and dtype, configs and overrides, errors, and parity with
`rocktrack detect` / `rocktrack track` / `rocktrack saliency` on the same frames."""

import numpy as np
import pytest

import rocktrack
from conftest import mot_rows, read_jsonl


def same(a, b):
    """Two Detections are equal column by column, bit for bit."""
    assert len(a) == len(b)
    for col in ("bbox", "centroid", "area", "confidence", "track_id"):
        np.testing.assert_array_equal(getattr(a, col), getattr(b, col), err_msg=col)
    if a.hu is None or b.hu is None:
        assert a.hu is None and b.hu is None
    else:
        np.testing.assert_array_equal(a.hu, b.hu)


@pytest.mark.parametrize("pipeline", ["saliency", "shape", "fused"])
def test_detect_columns(lab_frames, pipeline):
    d = rocktrack.detect(lab_frames[0], pipeline)
    n = len(d)
    assert n > 0
    assert d.bbox.shape == (n, 4) and d.bbox.dtype == np.float64
    assert d.centroid.shape == (n, 2)
    assert d.area.shape == (n,) and (d.area > 0).all()
    assert ((d.confidence >= 0) & (d.confidence <= 1)).all()
    assert (d.track_id == -1).all()
    assert d.image_shape == (480, 640)
    assert (d.hu is not None) == (pipeline != "saliency")
    rows = d.to_list()
    assert len(rows) == n and set(rows[0]) >= {"x", "y", "w", "h", "cx", "cy", "area", "confidence", "track_id", "hu"}
    assert rows[0]["x"] == d.bbox[0, 0]
    assert isinstance(d.decision, dict) and "kind" in d.decision
    assert len(d.ranked) >= n


def test_input_layouts_and_dtypes_give_the_same_detections(lab_frames):
    rgb = lab_frames[1]
    ref = rocktrack.detect(rgb, "shape")
    same(rocktrack.detect(rgb.astype(np.uint16) * 257, "shape"), ref)
    same(rocktrack.detect(rgb.astype(np.float32), "shape"), ref)
    same(rocktrack.detect(rgb.astype(np.float64), "shape"), ref)
    same(rocktrack.detect(np.asfortranarray(rgb), "shape"), ref)
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)
    same(rocktrack.detect(rgba, "shape"), ref)
    # A non-contiguous view (every other row and column) equals its contiguous copy.
    view = rgb[::2, ::2]
    assert not view.flags["C_CONTIGUOUS"]
    same(rocktrack.detect(view, "shape"), rocktrack.detect(np.ascontiguousarray(view), "shape"))
    # Channel-reversed view (negative strides) equals its copy too.
    bgr = rgb[:, :, ::-1]
    same(rocktrack.detect(bgr, "saliency"), rocktrack.detect(bgr.copy(), "saliency"))
    grey = rgb[:, :, 0]
    same(rocktrack.detect(grey[:, :, None], "shape"), rocktrack.detect(grey, "shape"))


def test_uint16_keeps_16_bit_precision():
    img = (np.arange(64 * 64, dtype=np.uint16).reshape(64, 64) * 13) % 65535
    d16 = rocktrack.detect(img, "shape")
    as_float = rocktrack.detect(img.astype(np.float32) / np.float32(257), "shape")
    same(d16, as_float)


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((10, 10), np.int64), "uint8, uint16, float32"),
        (np.zeros((10, 10, 2), np.uint8), "shape"),
        (np.zeros((0, 10), np.uint8), "non-empty"),
        (np.zeros((4, 4, 4, 4), np.uint8), "shape"),
        (np.full((8, 8), np.nan, np.float32), "finite"),
        ("not an image", "expected a numpy array"),
    ],
)
def test_bad_images_are_value_errors(bad, message):
    with pytest.raises(ValueError, match=message):
        rocktrack.detect(bad)


def test_configs_dicts_files_and_overrides(lab_frames, tmp_path):
    img = lab_frames[2]
    base = rocktrack.detect(img, "shape")
    h25 = rocktrack.detect(img, "shape", **{"shape.tail": 0.025})
    assert len(h25) != len(base)
    same(rocktrack.detect(img, config={"detector": "shape", "shape": {"tail": 0.025}}), h25)
    cfg = tmp_path / "c.toml"
    cfg.write_text('detector = "shape"\n[shape]\ntail = 0.025\n')
    same(rocktrack.detect(img, config=cfg), h25)
    same(rocktrack.detect(img, config=str(cfg)), h25)
    # Overrides apply after the file; `pipeline` after the file's detector.
    same(rocktrack.detect(img, config=cfg, **{"shape.tail": 0.05}), base)
    assert len(rocktrack.detect(img, "shape", **{"shape.max_blobs": 2})) <= 2
    p = rocktrack.Pipeline("shape", None, **{"shape.tail": 0.025})
    assert p.detector == "shape"
    assert p.config["shape"]["tail"] == pytest.approx(0.025)
    same(rocktrack.Detections._from_native(p.detect(img)), h25)


def test_config_errors(tmp_path):
    img = np.zeros((32, 32), np.uint8)
    with pytest.raises(rocktrack.ConfigError, match="not_a_key"):
        rocktrack.detect(img, "shape", **{"shape.not_a_key": 1})
    with pytest.raises(rocktrack.ConfigError, match="tail"):
        rocktrack.detect(img, "shape", **{"shape.tail": 0.7})
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.detect(img, "nope")
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.detect(img, config={"shape": {"tail": "lots"}})
    cfg = tmp_path / "bad.toml"
    cfg.write_text('detector = "shape"\n\n[shape]\nnot_a_key = 3\n')
    with pytest.raises(rocktrack.ConfigError) as e:
        rocktrack.detect(img, config=cfg)
    assert str(e.value).startswith(f"{cfg}:4:")
    assert issubclass(rocktrack.ConfigError, ValueError)
    with pytest.raises(FileNotFoundError, match="no such file"):
        rocktrack.detect(img, config=tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="threads"):
        rocktrack.detect(img, threads=0)
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.detect(img, **{"shape.tail": None})


def test_thread_count_never_changes_results(lab_frames):
    for pipeline in ("saliency", "fused"):
        same(
            rocktrack.detect(lab_frames[3], pipeline, threads=1),
            rocktrack.detect(lab_frames[3], pipeline, threads=2),
        )


@pytest.mark.parametrize("pipeline", ["saliency", "shape", "fused"])
def test_detect_equals_cli(cli, lab_dir, lab_frames, tmp_path, pipeline):
    out = tmp_path / "dets.jsonl"
    cli("detect", "--pipeline", pipeline, lab_dir, "-o", out)
    rows = read_jsonl(out)
    for k, img in enumerate(lab_frames):
        mine = rocktrack.detect(img, pipeline).to_list()
        theirs = [r for r in rows if r["frame"] == k + 1]
        assert len(mine) == len(theirs), f"frame {k + 1}"
        for m, t in zip(mine, theirs):
            assert (m["x"], m["y"], m["w"], m["h"]) == (t["x"], t["y"], t["w"], t["h"])
            assert (m["cx"], m["cy"], m["area"], m["confidence"]) == (t["cx"], t["cy"], t["area"], t["conf"])
            assert m["hu"] == t["hu"]
            assert t["id"] == -1


@pytest.mark.parametrize("pipeline", ["saliency", "shape", "fused"])
def test_track_equals_cli(cli, lab_dir, lab_frames, tmp_path, pipeline):
    out = tmp_path / "pred.txt"
    cli("track", "--pipeline", pipeline, lab_dir, "-o", out)
    theirs = mot_rows(out)
    from_folder = list(rocktrack.track(lab_dir, pipeline))
    from_arrays = list(rocktrack.track(lab_frames, pipeline, batch_size=4))
    for run in (from_folder, from_arrays):
        assert [d.frame for d in run] == list(range(1, len(lab_frames) + 1))
        mine = np.vstack([d.to_mot() for d in run])
        np.testing.assert_array_equal(mine, theirs)


def test_track_runs_lazily_with_a_length(lab_dir, lab_frames):
    run = rocktrack.track(lab_dir, "shape")
    assert len(run) == len(lab_frames)
    gen = (f for f in lab_frames)
    lazy = rocktrack.track(gen, "shape", batch_size=1)
    with pytest.raises(TypeError):
        len(lazy)
    a = [d.to_mot() for d in lazy]
    b = [d.to_mot() for d in run]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_track_errors(lab_frames, tmp_path):
    with pytest.raises(ValueError, match="frame 2: frame is 320x240 but the sequence is 640x480"):
        list(rocktrack.track([lab_frames[0], lab_frames[0][::2, ::2]], "shape"))
    with pytest.raises(FileNotFoundError):
        rocktrack.track(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no image files"):
        rocktrack.track(tmp_path / "empty")
    with pytest.raises(ValueError, match="batch_size"):
        rocktrack.track(lab_frames, batch_size=0)


def test_saliency_maps(cli, lab_dir, lab_frames):
    m = rocktrack.saliency_maps(lab_frames[0])
    assert m["S"].dtype == np.float32 and m["S"].shape == (30, 40)
    for k in ("intensity", "colour", "orientation"):
        assert m[k].shape == (30, 40) and m[k].dtype == np.float32
    assert m["map_level"] == 4 and m["feature_maps"] is None
    assert m["roi_mask"].shape == (480, 640) and m["roi_mask"].dtype == bool
    same(m["rois"], rocktrack.detect(lab_frames[0], "saliency"))
    # The summary line (which --quiet drops).
    out = cli(
        "saliency", lab_dir / "img1" / "000001.png", "-o", lab_dir.parent / "sal", quiet=False
    ).stdout
    assert out.strip() == f"otsu level {m['otsu_level']}, {len(m['rois'])} ROIs, map 40x30"
    full = rocktrack.saliency_maps(lab_frames[0], feature_maps=True, map_level=3)
    assert full["S"].shape == (60, 80)
    assert len(full["feature_maps"]) == 42
    assert {f["kind"] for f in full["feature_maps"]} == {"intensity", "red_green", "blue_yellow", "orientation"}
    grey = rocktrack.saliency_maps(lab_frames[0][:, :, 0])
    assert grey["colour"] is None
    with pytest.raises(rocktrack.ConfigError, match="bogus"):
        rocktrack.saliency_maps(lab_frames[0], bogus=1)
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.saliency_maps(lab_frames[0], map_level=99)


def test_row_contiguous_views_convert_like_float_copies(lab_frames):
    """Crops, row steps and flipped rows have contiguous rows but are not contiguous arrays:
    they are converted row by row (with a tail when the width is not a multiple of 8). The
    reference is a contiguous float32 copy, which goes through the plain per-sample loop."""
    rgb = lab_frames[2]
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 7, np.uint8)], axis=2)
    rgb16 = rgb.astype(np.uint16) * 257 + np.uint16(3)
    views = [
        rgb[13:301, 5:338],
        rgb[::-1],
        rgb[::2, 3:],
        rgba[40:400, 1:350],
        rgb16[7:300, 3:333],
        (rgba.astype(np.uint16) * 257)[::-1, 2:301],
        rgb[10:290, 9:300, 1],
        rgb16[::-2, 1:, 2],
    ]
    for v in views:
        assert not v.flags["C_CONTIGUOUS"]
        want = v.astype(np.float32)
        if v.dtype == np.uint16:
            want = want / np.float32(257)
        got = rocktrack.saliency_maps(v, threads=1)
        ref = rocktrack.saliency_maps(np.ascontiguousarray(want), threads=1)
        for k in ("S", "intensity", "orientation"):
            np.testing.assert_array_equal(got[k], ref[k], err_msg=f"{k} {v.shape} {v.dtype}")
        same(got["rois"], ref["rois"])
