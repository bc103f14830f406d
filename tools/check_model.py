#!/usr/bin/env python3
"""check_model.py — verify the converted EfficientNet-Lite0 with OpenCV's own dnn module (Debian python3-opencv,
OpenCV 4.6: the same library pcanbnn links).

    check_model.py MODEL_DIR [--pth WHEEL_OR_PTH] [--photos DIR] [--labels FILE]

1. Classifies real photos from Debian's opencv-doc (squirrel, baboon, orange, ...): each whole photo warped to
   224×224, RGB, (x − 127)/128 — the preprocessing of the manifest — and prints the top-5 ImageNet labels (from
   opencv-doc's classification_classes_ILSVRC2012.txt; class indices when that file is missing).
2. With --pth: runs an independent numpy forward of the same network straight from the checkpoint (BatchNorm
   *not* folded, explicit SAME padding) on the first photo and prints the largest logit difference to OpenCV.
Exit status 1 when a file is missing or the numpy/OpenCV difference exceeds 1e-3.
"""
import argparse
import os
import sys

import numpy as np

try:
    import cv2
except ImportError:
    sys.stderr.write("check_model: needs OpenCV's Python module (Debian: apt-get install python3-opencv); "
                     "run it with /usr/bin/python3\n")
    sys.exit(1)

DOC = "/usr/share/doc/opencv-doc/examples/data"
PHOTOS = ["squirrel_cls.jpg", "baboon.jpg", "orange.jpg", "butterfly.jpg", "apple.jpg"]


def read_manifest(path):
    kv = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                k, v = line.split("=", 1)
                kv[k.strip()] = v.strip()
    return kv


def preprocess(path, man):
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        raise OSError("cannot read image %s" % path)
    mean = [float(v) for v in man["mean"].split()]
    return cv2.dnn.blobFromImage(img, scalefactor=float(man["scale"]),
                                 size=(int(man["input_width"]), int(man["input_height"])), mean=mean,
                                 swapRB=man["channel_order"] == "rgb", crop=False)


# ---- numpy reference, from the checkpoint, without the converter's BatchNorm folding -------------------------
def np_reference(pth, blob):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import convert_efficientnet as ce

    sd, _ = ce.read_checkpoint(pth)
    g = {k: v.astype(np.float64) for k, v in sd.items()}

    def bn(x, p):
        f = g[p + ".weight"] / np.sqrt(g[p + ".running_var"] + ce.BN_EPS)
        return x * f[:, None, None] + (g[p + ".bias"] - g[p + ".running_mean"] * f)[:, None, None]

    def same(x, k, s):
        pt, pb, o = ce.same_pads(x.shape[1], k, s)
        return np.pad(x, ((0, 0), (pt, pb), (pt, pb))), o

    def conv_full(x, w, s):  # x C×H×W, w O×C×k×k
        k = w.shape[2]
        xp, o = same(x, k, s)
        out = np.zeros((w.shape[0], o, o))
        for i in range(k):
            for j in range(k):
                out += np.einsum("oc,chw->ohw", w[:, :, i, j], xp[:, i:i + s * o:s, j:j + s * o:s])
        return out

    def conv_dw(x, w, s):  # w C×1×k×k
        k = w.shape[2]
        xp, o = same(x, k, s)
        out = np.zeros((x.shape[0], o, o))
        for i in range(k):
            for j in range(k):
                out += w[:, 0, i, j][:, None, None] * xp[:, i:i + s * o:s, j:j + s * o:s]
        return out

    def pw(x, w):
        return np.tensordot(w[:, :, 0, 0], x, axes=(1, 0))

    relu6 = lambda x: np.clip(x, 0.0, 6.0)  # noqa: E731
    x = blob[0].astype(np.float64)
    x = relu6(bn(conv_full(x, g["_conv_stem.weight"], 2), "_bn0"))
    for i, (k, s, e, cin, cout) in enumerate(ce.blocks()):
        p = "_blocks.%d." % i
        inp = x
        if e != 1:
            x = relu6(bn(pw(x, g[p + "_expand_conv.weight"]), p + "_bn0"))
        x = relu6(bn(conv_dw(x, g[p + "_depthwise_conv.weight"], s), p + "_bn1"))
        x = bn(pw(x, g[p + "_project_conv.weight"]), p + "_bn2")
        if s == 1 and cin == cout:
            x = x + inp
    x = relu6(bn(pw(x, g["_conv_head.weight"]), "_bn1"))
    feat = x.mean(axis=(1, 2))
    return g["_fc.weight"] @ feat + g["_fc.bias"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model_dir")
    ap.add_argument("--pth", help="wheel or .pth: also compare OpenCV with a numpy forward from the checkpoint")
    ap.add_argument("--photos", default=DOC)
    ap.add_argument("--labels", default=os.path.join(DOC, "dnn", "classification_classes_ILSVRC2012.txt"))
    a = ap.parse_args()

    man = read_manifest(os.path.join(a.model_dir, "manifest"))
    net = cv2.dnn.readNetFromONNX(os.path.join(a.model_dir, man["weights"]))
    labels = None
    if os.path.exists(a.labels):
        with open(a.labels) as f:
            labels = [l.strip() for l in f]
    else:
        print("labels file %s missing: printing class indices" % a.labels)

    print("OpenCV %s, model %s" % (cv2.__version__, os.path.join(a.model_dir, man["weights"])))
    first = None
    for name in PHOTOS:
        path = os.path.join(a.photos, name)
        if not os.path.exists(path):
            sys.stderr.write("check_model: photo %s missing (Debian package opencv-doc)\n" % path)
            return 1
        blob = preprocess(path, man)
        net.setInput(blob)
        logits = net.forward(man.get("classifier_layer", "logits"))[0].astype(np.float64)
        if first is None:
            first = (blob, logits)
        p = np.exp(logits - logits.max())
        p /= p.sum()
        top = np.argsort(-p)[:5]
        desc = ", ".join("%s %.3f" % ((labels[i].split(",")[0] if labels else "class %d" % i), p[i]) for i in top)
        print("%-16s %s" % (name, desc))

    if a.pth:
        ref = np_reference(a.pth, first[0])
        d = float(np.max(np.abs(ref - first[1])))
        print("numpy reference vs OpenCV on %s: max |logit difference| = %.3g (logit range %.3g)"
              % (PHOTOS[0], d, float(ref.max() - ref.min())))
        if d > 1e-3:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
