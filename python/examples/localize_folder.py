#!/usr/bin/env python3
"""Build a map from one folder of images and localize the images of another, printing recall@N.

    python3 localize_folder.py --database DB --queries Q [--method bodw20] [--model efficientnet-lite0]

DB and Q are folders in the place-recognition layout (images named @UTM_east@UTM_north@...@.jpg) or poses CSVs
(image,x,y,heading_deg). Every database image goes through the feature model (21 part descriptors), a codec is
trained on the database's descriptors, the map is built and saved (--save), then every query image is ranked
against it in one batch, and recall@1/5/10/20 at --distance metres is printed.
"""
import argparse
import os
import sys
import time

import numpy as np

import pcanbnn


def read_set(path):
    if os.path.isdir(path):
        return pcanbnn.Dataset.read_vpr(path)
    return pcanbnn.Dataset.read_csv(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--database", required=True)
    ap.add_argument("--queries", required=True)
    ap.add_argument("--model", default="efficientnet-lite0")
    ap.add_argument("--method", default="bodw20", help="bodw12/16/20, bin12/16/20, pca128, dcnn, bodf")
    ap.add_argument("--distance", type=float, default=25.0)
    ap.add_argument("--save", help="write the map here")
    a = ap.parse_args(argv)

    db, qs = read_set(a.database), read_set(a.queries)
    with pcanbnn.Context() as ctx:
        model = pcanbnn.Model(ctx, a.model)
        t0 = time.time()
        db_desc = [model.features(p)[0] for p in db.images]
        q_desc = [model.features(p)[0] for p in qs.images]
        t1 = time.time()
        print("features: %d database + %d query images, %.1f s" % (len(db_desc), len(q_desc), t1 - t0))

        per_part = a.method.startswith("bod")
        rows = np.concatenate(db_desc) if per_part else np.stack([d[0] for d in db_desc])
        bits = int("".join(c for c in a.method if c.isdigit()) or 20) if a.method.startswith(("bin", "bodw")) else 1
        dims = int(a.method[3:]) if a.method.startswith("pca") else 128
        codec = None if a.method == "dcnn" else pcanbnn.Codec.train(ctx, rows, pca_dims=dims, bits=bits)
        m = pcanbnn.Map.build(ctx, a.method, db_desc, codec=codec, names=db.images, poses=db.poses)
        if a.save:
            m.save(a.save)
        s = pcanbnn.Session(m)
        res = s.query(q_desc, k=min(20, len(m)))  # the batch form: (queries, k) arrays
        print("localized %d queries against %d map images (%s), %.3f s" % (len(q_desc), len(m), a.method,
                                                                           time.time() - t1))
        rec, first = pcanbnn.recall_at_n(res.ids, db.poses[:, :2], qs.poses[:, :2], distance=a.distance)
        for n, r in rec.items():
            print("recall@%d %.3f" % (n, r))
        print("queries without a positive within %g m: %d" % (
            a.distance, sum(1 for i in range(len(qs)) if np.min(np.hypot(*(db.poses[:, :2] - qs.poses[i, :2]).T))
                            > a.distance)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
