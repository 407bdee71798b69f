#!/usr/bin/env python3
"""Independent check of a quicksand H5MD file with h5py (called by tests/test_h5md.cpp).

usage: check_h5md.py FILE.h5 EXPECTED.json       layout + values
       check_h5md.py --xdmf FILE.xdmf FILE.h5    the sidecar's grids resolve into the file

Exit code 0 if everything holds; otherwise prints what failed and exits 1.
"""
import json
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)


def s(v):
    """A string attribute: H5MD wants variable-length UTF-8, which h5py gives back as str."""
    expect(isinstance(v, str), f"string {v!r} is variable-length UTF-8 (h5py str), not {type(v).__name__}")
    return v.decode() if isinstance(v, bytes) else str(v)


def ds_strings(d):
    """A string dataset: variable-length UTF-8 (h5py reads those as bytes unless asked with asstr())."""
    info = h5py.check_string_dtype(d.dtype)
    expect(info is not None and info.encoding == "utf-8" and info.length is None,
           f"{d.name} is variable-length UTF-8 ({info})")
    v = d.asstr()[()]
    return v if isinstance(v, str) else list(v)


def check_file(path, exp):
    n, nf, ns, nc = exp["n"], exp["frames"], exp["samples"], exp["contacts"]
    with h5py.File(path, "r") as f:
        expect(list(f["h5md"].attrs["version"]) == [1, 1], "h5md version [1, 1]")
        expect(s(f["h5md/creator"].attrs["name"]) == "quicksand", "creator name")
        expect(s(f["h5md/creator"].attrs["version"]) == exp["code_version"], "creator version")
        expect(s(f["h5md/author"].attrs["name"]) == "quicksand user", "author name")
        box = f["particles/all/box"]
        expect(int(box.attrs["dimension"]) == 2, "box dimension 2")
        expect([s(b) for b in box.attrs["boundary"]] == ["none", "none"], "box boundary none none")
        edges = box["edges/value"][()]
        expect(edges.shape == (nf, 2), f"box edges element [F][2], not {edges.shape}")
        expect(box["edges/step"].id == f["particles/all/position/step"].id, "box edges/step linked to position")
        pos = f["particles/all/position/value"][()]
        rad = f["particles/all/radius"][()]
        for k in range(nf):
            top = (pos[k, :, 1] + rad).max()
            expect(edges[k, 0] == exp["edges"][0] and edges[k, 1] >= top, f"frame {k}: box holds every particle")
            expect(k == 0 or edges[k, 1] >= edges[k - 1, 1], f"frame {k}: box top never shrinks")
        p = f["particles/all"]
        for el, shape in (("position", (nf, n, 2)), ("velocity", (nf, n, 2)), ("angular_velocity", (nf, n))):
            for d in ("step", "time", "value"):
                expect(d in p[el], f"particles/all/{el}/{d} exists")
            expect(p[el]["value"].shape == shape, f"{el} value shape {p[el]['value'].shape} != {shape}")
            expect(p[el]["step"].shape == (nf,), f"{el} step shape")
            expect(p[el]["value"].maxshape[0] is None, f"{el} value is extendible")
            expect(p[el]["value"].chunks is not None, f"{el} value is chunked")
            expect(p[el]["step"].id == p["position/step"].id, f"{el}/step is a hard link to position/step")
        expect(s(p["position/value"].attrs["unit"]) == "m", "position unit m")
        expect(s(p["velocity/value"].attrs["unit"]) == "m s-1", "velocity unit m s-1")
        expect(s(p["position/time"].attrs["unit"]) == "s", "time unit s")
        for d, dt in (("id", np.uint32), ("species", np.int32), ("radius", np.float64)):
            expect(p[d].shape == (n,), f"{d} shape")
            expect(p[d].dtype == dt, f"{d} dtype {p[d].dtype}")
        expect(list(p["id"][()]) == exp["ids"], "ids")
        expect(list(p["position/step"][()]) == exp["steps"], "frame steps")
        for k, i, x, y in exp["positions"]:
            expect(float(p["position/value"][k, i, 0]) == x and float(p["position/value"][k, i, 1]) == y,
                   f"position[{k}][{i}]")
        o = f["observables"]
        for el in ("depth", "velocity", "acceleration", "force", "contacts"):
            expect(o["intruder"][el]["value"].shape == (ns,), f"intruder {el} shape")
            expect(o["intruder"][el]["step"].shape == (ns,), f"intruder {el} step shape")
        expect(list(o["intruder/depth/value"][()]) == exp["depth"], "intruder depth values")
        expect(s(o["intruder/force/value"].attrs["unit"]) == "N", "force unit N")
        for w in exp["walls"]:
            expect(o["walls"][w]["force/value"].shape == (nf, 2), f"wall {w} force shape")
        expect(list(o["coordination_number/value"][()]) == exp["coordination"], "coordination number")
        c = f["contacts"]
        expect(c["pair"].shape == (nc, 2) and c["pair"].dtype == np.uint32, "contacts/pair [C][2] uint32")
        for d in ("wall", "fn", "ft", "delta"):
            expect(c[d].shape == (nc,), f"contacts/{d} shape")
        off, cnt = c["offset/value"][()], c["count/value"][()]
        expect(len(off) == nf and off[0] == 0, "contacts offset starts at 0")
        expect(all(off[t + 1] == off[t] + cnt[t] for t in range(nf - 1)), "offset[t+1] = offset[t] + count[t]")
        expect(int(cnt.sum()) == nc, "counts add up to the contacts")
        expect(list(f["quicksand/committed"][()]) == [nf, ns, nc], "committed counts")
        par = f["parameters"]
        for k, v in exp["parameters"].items():
            got = par.attrs.get(k)
            if isinstance(v, str):
                expect(got is not None and s(got) == v, f"parameter {k} = {got!r}, expected {v!r}")
            else:  # numbers are numbers, at full precision
                expect(got is not None and not isinstance(got, (str, bytes)) and got == v, f"parameter {k} = {got!r}, expected {v!r}")
        expect(int(par.attrs["seed"]) == exp["seed"], "seed")
        expect(ds_strings(par["scene_text"]) == exp["scene_text"], "scene_text")
        expect(ds_strings(par["material_names"]) == exp["materials"], "material names")


def check_xdmf(xdmf, h5):
    root = ET.parse(xdmf).getroot()
    coll = root.find("Domain/Grid")
    expect(coll is not None and coll.get("CollectionType") == "Temporal", "temporal collection")
    grids = coll.findall("Grid")
    with h5py.File(h5, "r") as f:
        pos = f["particles/all/position/value"]
        times = f["particles/all/position/time"][()]
        expect(len(grids) == pos.shape[0], f"{len(grids)} grids for {pos.shape[0]} frames")
        for k, g in enumerate(grids):
            expect(float(g.find("Time").get("Value")) == times[k], f"grid {k} time")
            topo = g.find("Topology")
            expect(topo.get("TopologyType") == "Polyvertex", "Polyvertex")
            expect(int(topo.get("NumberOfElements")) == pos.shape[1], "N nodes")
            expect(not any(e.get("ItemType") == "HyperSlab" for e in g.iter("DataItem")), "no HyperSlab items")
            geo = g.find("Geometry")
            expect(geo.get("GeometryType") == "XY", "XY geometry")
            for item in g.iter("DataItem"):
                fname, path = item.text.strip().rsplit(":", 1)
                with h5py.File(os.path.join(os.path.dirname(xdmf), fname), "r") as d:
                    expect(path in d, f"{fname}:{path} exists")
                    if path not in d:
                        continue
                    dims = [int(v) for v in item.get("Dimensions").split()]
                    expect(list(d[path].shape) == dims, f"{fname}:{path} has the declared dimensions {dims}")
                    if path == f"/position/{k}":  # the frame's positions, through the virtual dataset
                        expect((d[path][()] == pos[k]).all(), f"grid {k} positions are frame {k}'s")


def main():
    if sys.argv[1] == "--xdmf":
        check_xdmf(sys.argv[2], sys.argv[3])
    else:
        with open(sys.argv[2]) as j:
            check_file(sys.argv[1], json.load(j))
    for msg in failures:
        print("FAILED:", msg)
    if not failures:
        print("OK")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
