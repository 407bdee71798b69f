#!/usr/bin/env python3
"""Independent check, with h5py, of the run.h5 of a real `quicksand run` (tests/test_cli_run.cpp).

usage: check_run_h5.py FILE.h5 whole|killed

Opens the file as a SWMR reader (h5py.File(path, "r", swmr=True)), reads what /quicksand/committed
says was flushed, and checks:
  - units of every dataset that has one;
  - /parameters: the scene keys, dt, z_surface, intruder_id, material and wall names;
  - /result (whole: every key, regime, z_max = the deepest intruder sample, steps = the last
    frame's step; killed: absent or empty);
  - the contact table against the frame's own forces, frame by frame: each overlap recomputed from
    the frame's positions and radii, F_n >= 0, |F_t| <= mu F_n, the sum of the intruder's contact
    forces = its /observables/intruder/force sample at that step, and each wall's force = minus
    the sum of its contacts' forces.
Prints one line of figures; exit code 0 if everything holds, else prints what failed and exits 1.
"""
import math
import sys

import h5py
import numpy as np

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)


def s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


WALL_NORMALS = {"floor": (0.0, 1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0)}  # sim/bed.cpp box_walls


def main():
    path, mode = sys.argv[1], sys.argv[2]
    with h5py.File(path, "r", swmr=True) as f:
        nf, ns, nc = (int(v) for v in f["quicksand/committed"][()])
        expect(nf > 0 and ns > 0, f"committed frames {nf}, samples {ns}")
        p = f["particles/all"]
        o = f["observables"]
        units = {
            "particles/all/position/value": "m",
            "particles/all/position/time": "s",
            "particles/all/velocity/value": "m s-1",
            "particles/all/angular_velocity/value": "rad s-1",
            "observables/intruder/depth/value": "m",
            "observables/intruder/velocity/value": "m s-1",
            "observables/intruder/acceleration/value": "m s-2",
            "observables/intruder/force/value": "N",
            "contacts/fn": "N",
            "contacts/ft": "N",
            "contacts/delta": "m",
        }
        for w in f["parameters/wall_names"][()]:
            units[f"observables/walls/{s(w)}/force/value"] = "N"
        for d, u in units.items():
            expect(d in f, f"{d} exists")
            if d in f:
                expect(s(f[d].attrs.get("unit", "")) == u, f"{d} unit '{s(f[d].attrs.get('unit', ''))}' != '{u}'")
        expect(s(f["h5md/modules/units"].attrs["system"]) == "SI", "units system SI")

        par = f["parameters"]
        for k in ("intruder.psi", "intruder.zeta", "bed.count", "bed.material.friction", "time.rule"):
            expect(k in par.attrs, f"parameter {k}")
        dt, zs, iid = float(par.attrs["dt"]), float(par.attrs["z_surface"]), int(par.attrs["intruder_id"])
        n = int(par.attrs["bed.count"]) + 1
        expect(dt > 0 and zs > 0, "dt and z_surface positive")
        expect(iid == n - 1, f"intruder id {iid} is the last of {n}")
        expect(p["position/value"].shape[1] == n, "N rows per frame")
        mats = [s(m) for m in par["material_names"][()]]
        walls = [s(w) for w in par["wall_names"][()]]
        expect(mats[:2] == ["bed", "intruder"], f"material names {mats}")
        expect(walls == ["floor", "left", "right"], f"wall names {walls}")
        mu = max(float(par.attrs[k]) for k in par.attrs if s(k).endswith("material.friction"))

        steps = p["position/step"][:nf]
        depth = o["intruder/depth/value"][:ns]
        sstep = o["intruder/depth/step"][:ns]
        iforce = o["intruder/force/value"][:ns]
        res = f["result"].attrs if "result" in f else {}
        if mode == "whole":
            for k in ("regime", "reason", "z_max", "steps", "time", "dt", "state_hash", "arrested", "reached_bottom"):
                expect(k in res, f"/result {k}")
            expect(s(res["regime"]) in ("arrested", "terminal-velocity", "accelerating", "decelerating", "undetermined"), "regime")
            zmax = float(s(res["z_max"]))
            expect(math.isclose(zmax, float(depth.max()), rel_tol=1e-3), f"z_max {zmax} vs deepest {depth.max()}")
            expect(int(s(res["steps"])) >= int(steps[-1]), "result steps >= the last frame's step")
            expect(isinstance(res["dt"], (float, np.floating)) and float(res["dt"]) == dt,
                   f"result dt {res['dt']!r} = parameters dt {dt!r}: a number, at full precision")
            expect(len(s(res["state_hash"])) == 16, "state hash: 16 hex digits")
        else:
            expect(len(res) == 0, "a killed run has no /result")

        off = f["contacts/offset/value"][:nf]
        cnt = f["contacts/count/value"][:nf]
        pair = f["contacts/pair"]
        wall = f["contacts/wall"]
        fn_all, ft_all, dl_all = f["contacts/fn"], f["contacts/ft"], f["contacts/delta"]
        radius = p["radius"][()]
        checked = worst_delta = worst_sum = worst_wall = 0.0
        sample_of_step = {int(st): k for k, st in enumerate(sstep)}
        matched = 0
        for t in range(nf):
            a, b = int(off[t]), int(off[t] + cnt[t])
            if b == a:
                continue
            pr, wl = pair[a:b], wall[a:b]
            fn, ft, dl = fn_all[a:b], ft_all[a:b], dl_all[a:b]
            x = p["position/value"][t]
            expect(bool(np.all(fn >= 0)), f"frame {t}: F_n >= 0")
            expect(bool(np.all(np.abs(ft) <= mu * fn * (1 + 1e-9) + 1e-300)), f"frame {t}: |F_t| <= mu F_n")
            expect(bool(np.all(dl > 0)), f"frame {t}: overlaps > 0")
            fi = np.zeros(2)
            fw = {w: np.zeros(2) for w in walls}
            scale = 0.0
            for (i, j), w_, fn_, ft_, dl_ in zip(pr, wl, fn, ft, dl):
                if w_:
                    nx, ny = WALL_NORMALS[walls[j]]
                    F = np.array([fn_ * nx - ft_ * ny, fn_ * ny + ft_ * nx])
                    fw[walls[j]] -= F
                    if i == iid:
                        fi += F
                    sd = (x[i][1] if walls[j] == "floor" else x[i][0] if walls[j] == "left" else f["particles/all/box/edges/value"][t][0] - x[i][0])
                    worst_delta = max(worst_delta, abs((radius[i] - sd) - dl_) / radius[i])
                else:
                    d = x[i] - x[j]
                    r = math.hypot(d[0], d[1])
                    nx, ny = d / r
                    worst_delta = max(worst_delta, abs((radius[i] + radius[j] - r) - dl_) / min(radius[i], radius[j]))
                    F = np.array([fn_ * nx - ft_ * ny, fn_ * ny + ft_ * nx])  # on i
                    if i == iid:
                        fi += F
                    elif j == iid:
                        fi -= F
                scale = max(scale, abs(fn_))
                checked += 1
            k = sample_of_step.get(int(steps[t]))
            if k is not None:
                matched += 1
                worst_sum = max(worst_sum, abs(fi[1] - iforce[k]) / max(scale, 1e-300))
            for w in walls:
                fv = o[f"walls/{w}/force/value"][t]
                worst_wall = max(worst_wall, float(np.max(np.abs(fv - fw[w]))) / max(scale, 1e-300))
        expect(checked > 0, "contacts were checked")
        expect(matched == nf, f"every frame matched to an intruder sample ({matched} of {nf})")
        expect(worst_delta < 1e-9, f"overlap recomputed from the frame's positions: worst relative error {worst_delta}")
        expect(worst_sum < 1e-9, f"intruder force = sum of its contacts: worst relative error {worst_sum}")
        expect(worst_wall < 1e-9, f"wall force = minus the sum of its contacts: worst relative error {worst_wall}")
        print(f"[measured] {mode} file: {nf} frames, {ns} samples, {int(checked)} contacts checked; worst relative "
              f"errors: overlap {worst_delta:.2e}, intruder force {worst_sum:.2e} ({matched} frames), wall forces "
              f"{worst_wall:.2e}; mu {mu}")
    for msg in failures:
        print("FAILED:", msg)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
