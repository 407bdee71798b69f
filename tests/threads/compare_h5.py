#!/usr/bin/python3
"""Compares two HDF5 files object by object, bitwise: every group, every dataset (dtype, shape,
bytes) and every attribute (value bytes). Differences are printed; exit 1 if any, 0 if none.

usage: compare_h5.py A.h5 B.h5 [--ignore-attr PATH@NAME ...] [--ignore-attr-prefix PATH@PREFIX ...]
An ignored attribute (e.g. /parameters@run.threads, which says how the run was made, or the
timings /result@stage_seconds.*) must exist in both files; its value may differ.
"""
import sys

import h5py
import numpy as np


def value_key(v):
    """What two values must share to be equal: dtype, shape and bytes; for variable-length
    strings (object arrays, whose bytes are pointers) the strings themselves."""
    a = np.asarray(v)
    if a.dtype == object:
        return "object", a.shape, [x.decode() if isinstance(x, bytes) else x for x in a.ravel().tolist()]
    return a.dtype.str, a.shape, a.tobytes()


def walk(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__("/" + name, obj))
    out["/"] = f
    return out


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        print(__doc__)
        return 2
    a_path, b_path, rest = args[0], args[1], args[2:]
    ignore, prefixes = set(), []
    while rest:
        if rest[0] not in ("--ignore-attr", "--ignore-attr-prefix") or len(rest) < 2:
            print("bad arguments:", rest)
            return 2
        (ignore.add if rest[0] == "--ignore-attr" else prefixes.append)(rest[1])
        rest = rest[2:]
    diffs = []
    with h5py.File(a_path, "r") as A, h5py.File(b_path, "r") as B:
        oa, ob = walk(A), walk(B)
        for name in sorted(set(oa) ^ set(ob)):
            diffs.append(f"{name}: only in {'A' if name in oa else 'B'}")
        compared = 0
        for name in sorted(set(oa) & set(ob)):
            x, y = oa[name], ob[name]
            if isinstance(x, h5py.Dataset) != isinstance(y, h5py.Dataset):
                diffs.append(f"{name}: a dataset in one file only")
                continue
            if isinstance(x, h5py.Dataset):
                if x.dtype != y.dtype or x.shape != y.shape:
                    diffs.append(f"{name}: dtype/shape {x.dtype}{x.shape} vs {y.dtype}{y.shape}")
                elif value_key(x[()]) != value_key(y[()]):
                    diffs.append(f"{name}: values differ")
                compared += 1
            for k in sorted(set(x.attrs) | set(y.attrs)):
                if k not in x.attrs or k not in y.attrs:
                    diffs.append(f"{name}@{k}: attribute in one file only")
                elif f"{name}@{k}" in ignore or any(f"{name}@{k}".startswith(p) for p in prefixes):
                    continue
                elif value_key(x.attrs[k]) != value_key(y.attrs[k]):
                    diffs.append(f"{name}@{k}: {x.attrs[k]!r} vs {y.attrs[k]!r}")
    for d in diffs:
        print("differs:", d)
    print(f"compared {len(oa)} objects, {compared} datasets: {len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
