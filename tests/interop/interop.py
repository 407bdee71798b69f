#!/usr/bin/python3
"""quicksand's interoperability tests with the real clients (docs/interop.md, "Clients").

usage: interop.py CLIENT RUN_DIR QUICKSAND [WORK_DIR]
  CLIENT  paraview | mdanalysis | lammps | ffmpeg | box
  RUN_DIR a finished `quicksand run tests/interop/splash.toml` (the ctest fixture interop.run)

Each check fails (exit 1) when its client is installed and the file is wrong; it is skipped (and under
CI=... fails)
(exit 77, ctest's SKIP_RETURN_CODE) with a message only when the client is absent.
Run with Debian's /usr/bin/python3 (h5py, MDAnalysis are Debian packages).
"""
import json
import math
import os
import re
import shutil
import struct
import subprocess
import time
import sys

SKIP = 77
failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAILED:", what, flush=True)
    return cond


def skip(msg):
    if os.environ.get("CI"):  # .ci/run installs every client (setup.sh --clients): absent there is a failure
        print("FAILED: under CI every client must be installed:", msg, flush=True)
        sys.exit(1)
    print("SKIPPED:", msg, "(install the clients with ./setup.sh --clients)", flush=True)
    sys.exit(SKIP)


def need_module(name, package):
    try:
        return __import__(name)
    except ImportError:
        skip(f"python module {name} not importable by {sys.executable} (Debian package {package})")


def run(cmd, **kw):
    print("$", " ".join(cmd), flush=True)
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def fresh(path):
    if os.path.exists(path):
        os.remove(path)
    return path


def load_run(run_dir):
    h5py = need_module("h5py", "python3-h5py")
    with h5py.File(os.path.join(run_dir, "run.h5"), "r") as f:
        p = f["particles/all"]
        return {
            "pos": p["position/value"][()], "vel": p["velocity/value"][()], "w": p["angular_velocity/value"][()],
            "time": p["position/time"][()], "step": p["position/step"][()], "radius": p["radius"][()],
            "id": p["id"][()], "species": p["species"][()], "edges": p["box/edges/value"][()],
            "params": dict(f["parameters"].attrs),
        }


# ---------------------------------------------------------------------------------------------

def check_box(run_dir, qs, work):
    r = load_run(run_dir)
    pos, rad, edges, sp = r["pos"], r["radius"], r["edges"], r["species"]
    F = pos.shape[0]
    bed = sp == 0
    worst = 0.0
    for k in range(F):
        x, y = pos[k, :, 0], pos[k, :, 1]
        W, top = edges[k]
        expect((x > 0).all() and (x < W).all() and (y > 0).all(), f"frame {k}: every centre inside the walls")
        expect((y + rad <= top).all(), f"frame {k}: every particle below the box top {top} (highest {(y + rad).max()})")
        # a particle pressed against a wall overlaps it by its contact deformation only
        over = max(((rad - x) / rad).max(), ((x + rad - W) / rad).max(), ((rad - y) / rad).max())
        worst = max(worst, over)
        expect(over <= 0.05, f"frame {k}: a particle overlaps a wall by {over:.3g} of its radius (> 5 %)")
    print(f"largest wall overlap: {worst:.3g} of a radius")
    bed_top0 = (pos[0, bed, 1] + rad[bed]).max()
    splash = max((pos[k, bed, 1] + rad[bed]).max() for k in range(F))
    print(f"bed top at release {bed_top0:.5f} m, highest grain {splash:.5f} m, box top {edges[-1][1]:.5f} m")
    expect(splash > bed_top0 + rad.min(), "the test run splashes grains above the bed (else it tests nothing)")
    expect(splash > edges[0][1], "a grain rises above the release frame's box top, so the box had to grow")


def run_pvbatch(cmd):
    """Runs pvbatch with a virtual display of its own when there is none (Debian's ParaView renders
    through X even off-screen; Xvfb -displayfd picks a free display and says when it is ready).
    Returns the process and whether the X connection itself failed."""
    env, xvfb = dict(os.environ), None
    if not env.get("DISPLAY"):
        if not shutil.which("Xvfb"):
            skip("no DISPLAY and no Xvfb (Debian package xvfb): Debian's pvbatch needs an X display to render")
        rfd, wfd = os.pipe()
        xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(wfd), "-screen", "0", "1024x768x24", "-nolisten", "tcp", "-ac"],
                                pass_fds=(wfd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(wfd)
        number = b""
        while not number.endswith(b"\n"):
            ch = os.read(rfd, 1)
            if not ch:
                break
            number += ch
        os.close(rfd)
        env["DISPLAY"] = ":" + number.decode().strip()
        print("Xvfb on", env["DISPLAY"], flush=True)
    try:
        p = run(cmd, timeout=300, env=env)
    finally:
        if xvfb:
            xvfb.terminate()
            xvfb.wait()
    x_failed = p.returncode != 0 and ("bad X server connection" in p.stderr or "Could not open display" in p.stderr)
    return p, x_failed


def check_paraview(run_dir, qs, work):
    pvbatch = shutil.which("pvbatch")
    if not pvbatch:
        skip("pvbatch (Debian package paraview) not installed")
    r = load_run(run_dir)
    F = r["pos"].shape[0]
    frames = sorted({0, F // 2, F - 1})
    exp = {"n": int(r["pos"].shape[1]), "times": [float(t) for t in r["time"]],
           "positions": {str(k): [[float(a), float(b)] for a, b in r["pos"][k]] for k in frames},
           "radius": [float(v) for v in r["radius"]]}
    ej = os.path.join(work, "paraview_expected.json")
    with open(ej, "w") as f:
        json.dump(exp, f)
    png = fresh(os.path.join(work, "paraview.png"))
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "paraview_open.py")
    cmd = [pvbatch, "--force-offscreen-rendering", script, os.path.join(run_dir, "run.xdmf"), ej, png]
    # Debian's ParaView renders through X (vtkXOpenGLRenderWindow) even off-screen: give it a virtual
    # display of its own (Xvfb -displayfd picks a free one and says when it is ready; xvfb-run -a
    # races with other X servers starting at the same time)
    for attempt in range(5):
        p, x_failed = run_pvbatch(cmd)
        if not x_failed:
            break
        print(f"attempt {attempt + 1}: the X display failed (not the file), trying a new one in {2 ** attempt} s",
              flush=True)
        time.sleep(2 ** attempt)
    print(p.stdout[-4000:], p.stderr[-2000:])
    expect(p.returncode == 0, f"pvbatch exit code {p.returncode} (139: a crash)")
    expect(os.path.exists(png), "ParaView rendered the picture")


def check_mdanalysis(run_dir, qs, work):
    try:
        import warnings
        warnings.simplefilter("ignore")
        import MDAnalysis as mda
    except ImportError:
        skip(f"MDAnalysis not importable by {sys.executable} (Debian package python3-mdanalysis)")
    r = load_run(run_dir)
    out = os.path.join(work, "mda")
    fresh(out + ".h5md")
    p = run([qs, "export", os.path.join(run_dir, "run.h5"), "--format", "mdanalysis", "-o", out])
    if not expect(p.returncode == 0, f"quicksand export --format mdanalysis: {p.stdout} {p.stderr}"):
        return
    u = mda.Universe(out + ".h5md")  # no topology file: MDAnalysis takes the atoms from the trajectory
    n, F = r["pos"].shape[0:2][::-1]
    print(f"MDAnalysis {mda.__version__}: {len(u.atoms)} atoms, {len(u.trajectory)} frames, units {u.trajectory.units}")
    expect(len(u.atoms) == n, f"{len(u.atoms)} atoms, expected {n}")
    expect(len(u.trajectory) == F, f"{len(u.trajectory)} frames, expected {F}")
    for ts in u.trajectory:
        k = ts.frame
        # MDAnalysis converts to its units: Angstrom, ps, Angstrom/ps, and holds float32
        expect(math.isclose(ts.time, r["time"][k] * 1e12, rel_tol=1e-12, abs_tol=1e-9),
               f"frame {k}: time {ts.time} ps, expected {r['time'][k] * 1e12} ps")
        x = ts.positions.astype(float) / 1e10  # m
        v = ts.velocities.astype(float) / 1e10 * 1e12  # m/s
        scale = float(abs(r["pos"][k]).max())
        expect(abs(x[:, :2] - r["pos"][k]).max() <= 1e-6 * scale, f"frame {k}: positions (float32) equal run.h5's")
        expect((x[:, 2] == 0).all(), f"frame {k}: z = 0")
        vs = max(float(abs(r["vel"][k]).max()), 1e-30)
        expect(abs(v[:, :2] - r["vel"][k]).max() <= 1e-6 * vs, f"frame {k}: velocities equal run.h5's")
        W, top = r["edges"][k]
        expect(ts.dimensions is not None and math.isclose(ts.dimensions[0] / 1e10, W, rel_tol=1e-6)
               and math.isclose(ts.dimensions[1] / 1e10, top, rel_tol=1e-6), f"frame {k}: box {ts.dimensions}")
    # the bare run.h5 is refused by MDAnalysis (2D, SI): that is why the export exists
    try:
        mda.Universe(os.path.join(run_dir, "run.h5"), format="H5MD")
        print("note: MDAnalysis opened run.h5 directly")
    except Exception as e:  # noqa: BLE001 (any refusal is fine)
        print(f"as documented, MDAnalysis refuses run.h5 itself: {type(e).__name__}: {str(e).splitlines()[0]}")


LAMMPS_IN = """units si
dimension 2
boundary f f p
atom_style sphere
atom_modify map array
comm_modify vel yes
read_data {data}
variable n equal count(all)
print "QS_DATA_ATOMS ${{n}}"
write_dump all custom {work}/lmp_data.txt id x y z vx vy radius mass modify format float %.17g
read_dump {dump} {step} x y vx vy box yes
print "QS_DUMP_ATOMS ${{n}}"
write_dump all custom {work}/lmp_dump.txt id x y z vx vy radius mass modify format float %.17g
fix 2d all enforce2d
run 0
print "QS_AFTER_RUN ${{n}}"
"""


def read_lmp_dump(path):
    with open(path) as f:
        lines = f.read().splitlines()
    i = lines.index("ITEM: NUMBER OF ATOMS")
    n = int(lines[i + 1])
    j = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    cols = lines[j].split()[2:]
    rows = {}
    for line in lines[j + 1:j + 1 + n]:
        v = line.split()
        rows[int(v[0])] = {c: float(x) for c, x in zip(cols, v)}
    return n, rows


def check_lammps(run_dir, qs, work):
    lmp = shutil.which("lmp") or shutil.which("lmp_serial") or shutil.which("lmp_stable")
    if not lmp:
        skip("LAMMPS (lmp, Debian package lammps) not installed")
    r = load_run(run_dir)
    F, n = r["pos"].shape[0:2]
    k = F // 2  # a frame in the middle of the run (grains in the air)
    h5 = os.path.join(run_dir, "run.h5")
    prefix = os.path.join(work, "lmp")
    for ext in (".data", ".dump", ".contacts.dump"):
        fresh(prefix + ext)
    p = run([qs, "export", h5, "--format", "lammps-data", "--frame", str(k), "-o", prefix])
    expect(p.returncode == 0, f"export lammps-data: {p.stdout} {p.stderr}")
    p = run([qs, "export", h5, "--format", "lammps-dump", "-o", prefix])
    expect(p.returncode == 0, f"export lammps-dump: {p.stdout} {p.stderr}")
    with open(prefix + ".dump") as f:
        head = f.read(200)
    expect(head.startswith("ITEM: TIME\n"), "the dump starts with ITEM: TIME")
    inp = os.path.join(work, "in.qs")
    with open(inp, "w") as f:
        f.write(LAMMPS_IN.format(data=prefix + ".data", dump=prefix + ".dump", step=int(r["step"][k]), work=work))
    for t in ("lmp_data.txt", "lmp_dump.txt"):
        fresh(os.path.join(work, t))
    p = run([lmp, "-in", inp, "-log", os.path.join(work, "log.lammps"), "-screen", "none"], cwd=work, timeout=300)
    with open(os.path.join(work, "log.lammps")) as f:
        log = f.read()
    ver = re.search(r"LAMMPS \((.*?)\)", log)
    print("LAMMPS", ver.group(1) if ver else "?", "exit", p.returncode)
    if not expect(p.returncode == 0 and "ERROR" not in log, "LAMMPS ran the input: " + log[-1500:] + p.stderr[-1500:]):
        return
    expect("Lost atoms" not in log, "no 'Lost atoms'")
    for tag in ("QS_DATA_ATOMS", "QS_DUMP_ATOMS", "QS_AFTER_RUN"):
        m = re.search(tag + r" (\d+)", log)
        expect(m is not None and int(m.group(1)) == n, f"{tag}: {m.group(1) if m else None} atoms, expected {n}")
    sp_rho = {0: float(r["params"]["resolved.bed_density"]), 1: float(r["params"]["intruder.material.rho"])}
    for name in ("lmp_data.txt", "lmp_dump.txt"):
        cnt, rows = read_lmp_dump(os.path.join(work, name))
        expect(cnt == n, f"{name}: {cnt} atoms")
        bad_x = bad_v = bad_m = 0
        for i in range(n):
            a = rows.get(int(r["id"][i]) + 1)
            if a is None:
                bad_x += 1
                continue
            # bitwise: %.17g text read back as double equals the HDF5 value exactly
            bad_x += not (a["x"] == r["pos"][k, i, 0] and a["y"] == r["pos"][k, i, 1] and a["z"] == 0.0)
            bad_v += not (a["vx"] == r["vel"][k, i, 0] and a["vy"] == r["vel"][k, i, 1])
            m = 4.0 / 3.0 * math.pi * r["radius"][i] ** 3 * sp_rho[int(r["species"][i])]
            bad_m += not (a["radius"] == r["radius"][i] and math.isclose(a["mass"], m, rel_tol=1e-14))
        expect(bad_x == 0, f"{name}: {bad_x} atoms whose coordinates differ from run.h5 frame {k} (bitwise)")
        expect(bad_v == 0, f"{name}: {bad_v} atoms whose velocities differ (bitwise)")
        expect(bad_m == 0, f"{name}: {bad_m} atoms whose radius or mass (4/3 pi r^3 rho) differ")


def check_ffmpeg(run_dir, qs, work):
    ffprobe = shutil.which("ffprobe")
    if not shutil.which("ffmpeg") or not ffprobe:
        skip("ffmpeg/ffprobe (Debian package ffmpeg) not installed")
    mp4 = os.path.join(run_dir, "run.mp4")
    if not expect(os.path.exists(mp4), "the run made run.mp4 (ffmpeg is installed)"):
        return
    with open(mp4, "rb") as f:
        data = f.read()
    boxes, off = [], 0
    while off + 8 <= len(data):
        size, kind = struct.unpack(">I4s", data[off:off + 8])
        if size == 1:
            size = struct.unpack(">Q", data[off + 8:off + 16])[0]
        boxes.append(kind.decode("latin1"))
        if size < 8:
            break
        off += size
    print("top-level MP4 boxes:", boxes)
    expect("moov" in boxes and "mdat" in boxes and boxes.index("moov") < boxes.index("mdat"),
           "faststart: the index (moov) comes before the media data (mdat)")
    p = run([ffprobe, "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
             "stream=nb_read_frames,width,height,codec_name", "-of", "json", mp4])
    info = json.loads(p.stdout)["streams"][0]
    pngs = len([f for f in os.listdir(os.path.join(run_dir, "frames")) if f.endswith(".png")])
    print("ffprobe:", info, "PNG frames:", pngs)
    expect(int(info["nb_read_frames"]) == pngs, f"{info['nb_read_frames']} video frames for {pngs} PNG frames")
    expect(info["codec_name"] == "h264", f"codec {info['codec_name']}")


def main():
    client, run_dir, qs = sys.argv[1:4]
    work = sys.argv[4] if len(sys.argv) > 4 else os.path.join(run_dir, "..", "work-" + client)
    os.makedirs(work, exist_ok=True)
    work = os.path.abspath(work)
    if not os.path.exists(os.path.join(run_dir, "run.h5")):
        print("FAILED: no", os.path.join(run_dir, "run.h5"), "(the interop.run fixture did not run?)")
        return 1
    {"paraview": check_paraview, "mdanalysis": check_mdanalysis, "lammps": check_lammps, "ffmpeg": check_ffmpeg,
     "box": check_box}[client](run_dir, qs, work)
    print("FAILED" if failures else "OK", client, f"({len(failures)} failures)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
