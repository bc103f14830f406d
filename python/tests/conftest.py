"""Shared fixtures: a host-backend context, random part descriptors, and (when the default model exists) the small
synthetic campus with its views in the place-recognition folder layout."""
import os
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
if os.path.join(ROOT, "python") not in sys.path and not os.environ.get("PCANBNN_TEST_INSTALLED"):
    sys.path.insert(0, os.path.join(ROOT, "python"))

import pcanbnn  # noqa: E402


def model_dir():
    base = os.environ.get("PCANBNN_MODELS") or os.path.join(ROOT, "models")
    d = os.path.join(base, "efficientnet-lite0")
    return d if os.path.isfile(os.path.join(d, "manifest")) else None


@pytest.fixture(scope="session")
def ctx():
    with pcanbnn.Context("host") as c:
        yield c


@pytest.fixture(scope="session")
def places():
    """30 places × 4 parts × 64-d descriptors; queries are the places' descriptors plus small noise."""
    rng = np.random.default_rng(7)
    db = rng.standard_normal((30, 4, 64)).astype(np.float32)
    q = (db + 0.05 * rng.standard_normal(db.shape)).astype(np.float32)
    return db, q


@pytest.fixture(scope="session")
def model():
    d = model_dir()
    if not d:
        pytest.skip("no feature model (make model)")
    return d


@pytest.fixture(scope="session")
def campus(tmp_path_factory):
    """The small synthetic campus (3 × 20 views at 320 × 240)."""
    d = str(tmp_path_factory.mktemp("campus"))
    pcanbnn.synth(d, preset="small", seed=1)
    return d


def vpr_layout(campus, out, db_traversal=0, q_traversal=1):
    """Copy a synthetic campus's views into database/ and queries/ with @UTM_east@UTM_north@...@heading@ names."""
    ds = pcanbnn.Dataset.read_csv(os.path.join(campus, "poses.csv"))
    for sub, t in (("database", db_traversal), ("queries", q_traversal)):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
        for i in range(len(ds)):
            img, x, y, h, tr = ds.view(i)
            if tr != t:
                continue
            name = "@%.2f@%.2f@10@S@@@@@%.1f@@@@@%d@.png" % (550000 + x, 4180000 + y, h, i)
            with open(img, "rb") as f, open(os.path.join(out, sub, name), "wb") as g:
                g.write(f.read())
    return out
