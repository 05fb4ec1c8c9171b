#!/usr/bin/python3
"""The numpy/scipy peer of magcal's POST /v1/sensors/{serial}/calibrations.

It does the work of a `method=auto` submission with attitudes, written as a careful
Python engineer would with Debian's python3-numpy and python3-scipy: read the JSON
body, fit the known-attitude model V = M C(yaw, pitch, roll) b(F, I, D) + c
(docs/spec/model.md §2 and §7) on the "fit" rows by linear least squares, refine it
with scipy's least_squares (Huber loss at 3 sigma, M, c, I and D free, F held at the
reference), evaluate the field error on the "validate" rows, and store the raw body
and the result durably (written and fsynced), as the service does before its 201.

    calibrate_peer.py BODY.json F_nT I_deg D_deg OUT_DIR

F, I and D are the site's reference field (tests/benchmarks/compare.sh asks the
service's /v1/field for them: the field model itself is not what is compared). It
prints one JSON line: the wall time of each step and the figures.
"""
import json
import os
import sys
import time

import numpy as np
from scipy.optimize import least_squares


def nav_field(f_nt, inc_deg, dec_deg):
    """The reference field in the North-Sky-East frame (model.md §1.2)."""
    i, d = np.radians(inc_deg), np.radians(dec_deg)
    x, y, z = f_nt * np.cos(i) * np.cos(d), f_nt * np.cos(i) * np.sin(d), f_nt * np.sin(i)
    return np.array([x, -z, y])


def body_field(yaw, pitch, roll, b):
    """C(yaw, pitch, roll) b for every row (model.md §2.1), angles in radians."""
    cb, sb = np.cos(yaw), np.sin(yaw)
    ca, sa = np.cos(pitch), np.sin(pitch)
    cg, sg = np.cos(roll), np.sin(roll)
    bx = ca * cb * b[0] + sa * b[1] - ca * sb * b[2]
    by = (sg * sb - cg * sa * cb) * b[0] + cg * ca * b[1] + (cg * sa * sb + sg * cb) * b[2]
    bz = (cg * sb + sg * sa * cb) * b[0] - sg * ca * b[1] + (cg * cb - sg * sa * sb) * b[2]
    return np.column_stack([bx, by, bz])


def main():
    body_path, f_nt, inc, dec, out_dir = sys.argv[1], *map(float, sys.argv[2:5]), sys.argv[5]
    times = {}
    t0 = time.perf_counter()
    with open(body_path, "rb") as fh:
        raw = fh.read()
    doc = json.loads(raw)
    cols = doc["samples"]["columns"]
    table = np.asarray(doc["samples"]["rows"], dtype=float)
    col = {name: table[:, k] for k, name in enumerate(cols)}
    validate = {s["id"] for s in doc.get("segments", []) if s.get("role") == "validate"}
    is_val = np.isin(col["segment"].astype(int), list(validate))
    angles = np.radians(np.column_stack([col["yaw_deg"], col["pitch_deg"], col["roll_deg"]]))
    v = np.column_stack([col["vx"], col["vy"], col["vz"]])
    times["parse_s"] = time.perf_counter() - t0

    t = time.perf_counter()
    fit_a, fit_v = angles[~is_val], v[~is_val]
    bb = body_field(*fit_a.T, nav_field(f_nt, inc, dec))
    design = np.column_stack([bb, np.ones(len(bb))])
    sol, *_ = np.linalg.lstsq(design, fit_v, rcond=None)
    m0, c0 = sol[:3].T, sol[3]
    sigma = float(np.std(fit_v - design @ sol))
    times["linear_s"] = time.perf_counter() - t

    t = time.perf_counter()

    def residuals(p):
        m, c = p[:9].reshape(3, 3), p[9:12]
        pred = body_field(*fit_a.T, nav_field(f_nt, p[12], p[13])) @ m.T + c
        return ((fit_v - pred) / sigma).ravel()

    x0 = np.concatenate([m0.ravel(), c0, [inc, dec]])
    res = least_squares(residuals, x0, loss="huber", f_scale=3.0, x_scale="jac")
    m, c = res.x[:9].reshape(3, 3), res.x[9:12]
    times["robust_s"] = time.perf_counter() - t

    t = time.perf_counter()
    val_a, val_v = angles[is_val], v[is_val]
    comp = np.linalg.solve(m, (val_v - c).T).T
    field_error = np.linalg.norm(comp, axis=1) - f_nt
    result = {
        "matrix": m.tolist(), "offset": c.tolist(),
        "inclination_deg": res.x[12], "declination_deg": res.x[13],
        "field_error_rms_nT": float(np.sqrt(np.mean(field_error ** 2))) if len(val_v) else None,
        "rows": len(table), "fit_rows": len(fit_v), "validate_rows": len(val_v),
        "nfev": res.nfev, "status": res.status,
    }
    times["evaluate_s"] = time.perf_counter() - t

    t = time.perf_counter()
    os.makedirs(out_dir, exist_ok=True)
    for name, data in (("raw_body.json", raw), ("calibration.json", json.dumps(result).encode())):
        with open(os.path.join(out_dir, name), "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    times["store_s"] = time.perf_counter() - t
    times["total_s"] = time.perf_counter() - t0
    print(json.dumps({**times, **result}))


if __name__ == "__main__":
    main()
