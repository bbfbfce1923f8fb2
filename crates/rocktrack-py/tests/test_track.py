"""Streaming trackers: the pipeline's tracking equals a hand-driven Tracker; errors."""

import numpy as np
import pytest

import rocktrack


def test_tracker_over_detect_equals_track(lab_frames):
    for pipeline, kind in (("saliency", "centroid"), ("shape", "shape")):
        tracker = rocktrack.Tracker(kind)
        by_hand = [tracker.update(rocktrack.detect(f, pipeline)) for f in lab_frames]
        by_track = list(rocktrack.track(lab_frames, pipeline))
        for a, b in zip(by_hand, by_track):
            np.testing.assert_array_equal(a.track_id, b.track_id)
            np.testing.assert_array_equal(a.bbox, b.bbox)
            assert (a.track_id >= 0).all()


def test_tracker_parameters(lab_frames):
    dets = [rocktrack.detect(f, "saliency") for f in lab_frames]
    wide = rocktrack.Tracker("centroid", gate={"kind": "pixels", "value": 500.0}, area_ratio=100.0)
    narrow = rocktrack.Tracker("centroid", gate={"kind": "pixels", "value": 0.5})
    ids_wide = [wide.update(d).track_id for d in dets]
    ids_narrow = [narrow.update(d).track_id for d in dets]
    # With a half-pixel gate nothing is matched: every detection gets a new id.
    flat = np.concatenate(ids_narrow)
    assert len(set(flat.tolist())) == len(flat)
    assert len(set(np.concatenate(ids_wide).tolist())) < len(flat)
    t = rocktrack.Tracker("shape", max_cost=0.2, assignment="hungarian", frame_width=640)
    assert t.kind == "shape"
    out = t.update(rocktrack.detect(lab_frames[0], "shape"))
    assert (out.track_id == np.arange(len(out))).all()


def test_ids_are_never_reused_after_reset():
    t = rocktrack.Tracker("centroid", frame_width=100)
    d = rocktrack.Detections([[10, 10, 5, 5], [50, 50, 5, 5]])
    assert t.update(d).track_id.tolist() == [0, 1]
    assert t.update(d).track_id.tolist() == [0, 1]
    t.reset()
    assert t.update(d).track_id.tolist() == [2, 3]


def test_detections_built_by_hand():
    d = rocktrack.Detections([[0, 0, 4, 2]])
    assert d.centroid.tolist() == [[2.0, 1.0]] and d.area.tolist() == [8.0]
    assert d.confidence.tolist() == [1.0] and d.track_id.tolist() == [-1]
    assert len(rocktrack.Detections(np.empty((0, 4)))) == 0
    assert d[0]["w"] == 4.0 and d[-1]["h"] == 2.0
    with pytest.raises(IndexError):
        d[1]
    with pytest.raises(ValueError, match="to_mot"):
        d.to_mot()
    assert d.to_mot(3).tolist() == [[3, -1, 0, 0, 4, 2, 1]]


def test_tracker_errors():
    with pytest.raises(ValueError, match="kind"):
        rocktrack.Tracker("kalman")
    with pytest.raises(rocktrack.ConfigError, match="bogus"):
        rocktrack.Tracker("centroid", bogus=1)
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.Tracker("shape", max_cost=-1.0)
    with pytest.raises(rocktrack.ConfigError):
        rocktrack.Tracker("centroid", gate={"kind": "pixels", "value": "far"})
    with pytest.raises(ValueError, match="frame_width"):
        rocktrack.Tracker("centroid", frame_width=0)
    t = rocktrack.Tracker("centroid")
    with pytest.raises(ValueError, match="frame width"):
        t.update(rocktrack.Detections([[0, 0, 1, 1]]))
    with pytest.raises(TypeError):
        t.update({"bbox": np.zeros((1, 4))})
    with pytest.raises(ValueError, match="non-negative"):
        t.update(rocktrack.Detections([[0, 0, -1, 1]], image_shape=(10, 10)))
    with pytest.raises(ValueError, match="not finite"):
        t.update(rocktrack.Detections([[0, 0, 1, 1]], area=[np.inf], image_shape=(10, 10)))
