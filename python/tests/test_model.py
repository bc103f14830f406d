"""The CNN front end, the view overlap, the synthetic campus and the recall experiment through Python (needs the
default feature model, `make model`)."""
import os

import numpy as np
import pytest

import pcanbnn
from conftest import vpr_layout


def test_features_path_and_array_agree(ctx, model, campus):
    m = pcanbnn.Model(ctx, model)
    img = os.path.join(campus, "images", "t0_00003.png")
    d1, b1 = m.features(img)
    assert d1.dtype == np.float32 and d1.ndim == 2 and d1.shape[1] == m.dim
    assert b1.shape == (d1.shape[0], 4) and d1.shape[0] > 1
    with pytest.raises(TypeError, match="uint8"):
        m.features(np.zeros((240, 320, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="H, W, 3"):
        m.features(np.zeros((240, 320), dtype=np.uint8))
    rgb = np.random.default_rng(1).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    d2, b2 = m.features(rgb)
    d3, b3 = m.features(np.ascontiguousarray(rgb[:, :, ::-1]), order="bgr")
    np.testing.assert_array_equal(d2, d3)
    np.testing.assert_array_equal(b2, b3)
    whole = pcanbnn.Model(ctx, model, proposer=None)
    d4, b4 = whole.features(img)
    assert d4.shape == (1, m.dim) and tuple(b4[0]) == (0, 0, 320, 240)


def test_overlap(campus):
    a = os.path.join(campus, "images", "t0_00003.png")
    same = pcanbnn.overlap(a, a)
    assert same["inliers"] > 20 and same["reason"] is None
    raw = pcanbnn.overlap(a, a, verify="none")
    assert raw["inliers"] == raw["matches"] >= same["inliers"]
    with pytest.raises(ValueError):
        pcanbnn.overlap(a, a, verify="magic")
    # the VFC demo's matcher on OpenCV's default keypoints: fewer keypoints, and options reach the library
    demo = pcanbnn.overlap(a, a, ratio=1.5, contrast=0.04, matching="ratio")
    assert demo["keypoints"][0] < same["keypoints"][0] and demo["inliers"] > 20
    with pytest.raises(ValueError):
        pcanbnn.overlap(a, a, matching="nearest")
    with pytest.raises(pcanbnn.Error):
        pcanbnn.overlap(a, a, contrast=0)


def test_recall_on_two_traversals(ctx, model, campus, tmp_path):
    ds = pcanbnn.Dataset.read_csv(os.path.join(campus, "poses.csv"))
    out = tmp_path / "rec"
    r = pcanbnn.recall(ctx, ds.traversal(0), ds.traversal(1), str(out), model=model, methods="dcnn,bodw16")
    assert set(r["recall"]) == {"dcnn", "bodw16"}
    for rec in r["recall"].values():
        assert 0 <= rec[1] <= rec[5] <= rec[10] <= rec[20] <= 1
    assert r["queries"] == 20 and 0 < r["evaluated"] <= 20
    for f in ("recall.csv", "queries.csv", "recall_dcnn.png", "recall_bodw16.png"):
        assert (out / f).stat().st_size > 0
    # the same views in the @UTM@ layout (positions offset, names differ): the same figures
    v = vpr_layout(campus, str(tmp_path / "vpr"))
    r2 = pcanbnn.recall(ctx, os.path.join(v, "database"), os.path.join(v, "queries"), str(tmp_path / "rec2"),
                        model=model, methods="dcnn,bodw16")
    assert r2["recall"]["dcnn"] == r["recall"]["dcnn"]  # no training: only the database order differs
    for n in (1, 5, 10, 20):  # codecs trained on the rows in another order round differently
        assert abs(r2["recall"]["bodw16"][n] - r["recall"]["bodw16"][n]) <= 0.15


def test_eval_and_synth(ctx, model, campus, tmp_path):
    assert os.path.isfile(os.path.join(campus, "poses.csv")) and os.path.isfile(os.path.join(campus, "world.json"))
    r = pcanbnn.eval(ctx, campus, str(tmp_path / "rep"), model=model, methods="dcnn", tasks=30, candidates=20,
                     per_band=10)
    assert r["candidates"] == 20 and 0 < r["tasks"] <= 30
    assert set(r["rates"]) == {"dcnn"}
    assert set(r["rates"]["dcnn"]) >= {"0-20", "0-100", "NO"}
    assert 0 <= r["rates"]["dcnn"]["0-100"] <= 1
    assert (tmp_path / "rep" / "report.md").stat().st_size > 0
