"""python/examples/ on the small synthetic campus (needs the default feature model, `make model`): each example
runs as a user would run it, on a folder in the place-recognition layout made from the campus."""
import os
import re
import subprocess
import sys

from conftest import HERE, ROOT, model_dir, vpr_layout

EXAMPLES = os.path.join(HERE, "..", "examples")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(ROOT, "python") + os.pathsep + env.get("PYTHONPATH", "")
    env["PCANBNN_MODELS"] = os.path.dirname(model_dir())
    return env


def test_localize_folder(model, campus, tmp_path):
    v = vpr_layout(campus, str(tmp_path / "vpr"))
    out = subprocess.run([sys.executable, os.path.join(EXAMPLES, "localize_folder.py"), "--database",
                          os.path.join(v, "database"), "--queries", os.path.join(v, "queries"), "--method", "bodw16",
                          "--save", str(tmp_path / "m.map")], env=_env(), capture_output=True, text=True,
                         timeout=600)
    print(out.stdout, out.stderr)
    assert out.returncode == 0
    rec = {int(n): float(r) for n, r in re.findall(r"^recall@(\d+) ([0-9.]+)$", out.stdout, re.M)}
    assert sorted(rec) == [1, 5, 10, 20]
    assert all(0 <= rec[n] <= 1 for n in rec)
    assert rec[1] <= rec[5] <= rec[10] <= rec[20]
    assert rec[20] == 1.0  # 20 database images: the top 20 holds every one
    assert os.path.getsize(tmp_path / "m.map") > 0
