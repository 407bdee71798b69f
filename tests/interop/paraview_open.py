"""Opens a quicksand run.xdmf in ParaView the ordinary way and renders one frame (run by pvbatch).

usage: pvbatch --force-offscreen-rendering paraview_open.py RUN.xdmf EXPECTED.json OUT.png

EXPECTED.json (written by interop.py from run.h5 with h5py): n, times, positions of frame k (for
three frames), radius. For OpenDataFile (which picks Xdmf3ReaderS), Xdmf3ReaderS, Xdmf3ReaderT
and the legacy XDMFReader: the point count, every time step, the point arrays, the positions and
radii of the frames in EXPECTED. Then draws the last frame as discs of their radius (Point
Gaussian, scaled by the radius array; docs/interop.md) to OUT.png. Exit 0 if all holds, 1 if not.
"""
import json
import os
import sys

from paraview import servermanager
from paraview.simple import (ColorBy, GetActiveViewOrCreate, OpenDataFile, ResetCamera, SaveScreenshot, Show,
                             UpdatePipeline, XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT)
from vtkmodules.numpy_interface import dataset_adapter as dsa

xdmf, expected_path, png = sys.argv[1:4]
with open(expected_path) as f:
    exp = json.load(f)
failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAILED:", what, flush=True)


def fetch(reader, t):
    reader.UpdatePipeline(t)
    d = servermanager.Fetch(reader)
    while d is not None and d.IsA("vtkMultiBlockDataSet"):
        d = d.GetBlock(0)
    return d


readers = [("OpenDataFile", lambda: OpenDataFile(xdmf)), ("Xdmf3ReaderS", lambda: Xdmf3ReaderS(FileName=xdmf)),
           ("Xdmf3ReaderT", lambda: Xdmf3ReaderT(FileName=xdmf)), ("XDMFReader", lambda: XDMFReader(FileNames=[xdmf]))]
last = None
for name, make in readers:
    r = make()
    expect(r is not None, f"{name}: opens {xdmf}")
    if r is None:
        continue
    times = list(r.TimestepValues)
    expect(len(times) == len(exp["times"]), f"{name}: {len(times)} time steps, expected {len(exp['times'])}")
    expect(all(abs(a - b) <= 1e-12 * max(1, abs(b)) for a, b in zip(times, exp["times"])), f"{name}: the times")
    for k, pos in exp["positions"].items():
        k = int(k)
        d = fetch(r, exp["times"][k])
        expect(d is not None and d.GetNumberOfPoints() == exp["n"],
               f"{name}: frame {k} has {d.GetNumberOfPoints() if d else None} points, expected {exp['n']}")
        if d is None:
            continue
        w = dsa.WrapDataObject(d)
        arrays = set(w.PointData.keys())
        for a in ("velocity", "angular_velocity", "radius", "species", "id"):
            expect(a in arrays, f"{name}: point array {a} (have {sorted(arrays)})")
        pts = w.Points
        ok = all(pts[i][0] == x and pts[i][1] == y for i, (x, y) in enumerate(pos))
        expect(ok, f"{name}: frame {k} positions equal run.h5's")
        if "radius" in arrays:
            expect([float(v) for v in w.PointData["radius"]] == exp["radius"], f"{name}: radii equal run.h5's")
    print(f"{name} ({r.GetXMLName()}): {len(times)} time steps checked", flush=True)
    if name == "OpenDataFile":
        last = r

# One picture of the last frame: discs of their true radius (Point Gaussian scaled by radius)
if last is not None:
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [400, 400]
    view.ViewTime = exp["times"][-1]
    view.OrientationAxesVisibility = 0
    disp = Show(last, view)
    disp.SetRepresentationType("Point Gaussian")
    disp.ShaderPreset = "Plain circle"
    disp.ScaleByArray = 1
    disp.SetScaleArray = ["POINTS", "radius"]
    disp.UseScaleFunction = 0  # the array's values as they are: disc radius = GaussianRadius * radius
    disp.GaussianRadius = 1.0
    ColorBy(disp, ("POINTS", "velocity", "Magnitude"))
    view.ResetCamera()
    SaveScreenshot(png, view, ImageResolution=[400, 400])
    print("wrote", png, flush=True)
    # not blank: many pixels differ from the background, in more than a few colours
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    rd = vtkPNGReader()
    rd.SetFileName(png)
    rd.Update()
    img = vtk_to_numpy(rd.GetOutput().GetPointData().GetScalars())[:, :3]
    bg = img[0]
    drawn = int((abs(img.astype(int) - bg.astype(int)).sum(axis=1) > 30).sum())
    colours = len({tuple(p) for p in img[::7]})
    print(f"picture: {drawn} of {len(img)} pixels drawn, {colours} colours", flush=True)
    expect(drawn > 0.05 * len(img), f"the picture is not blank ({drawn} of {len(img)} pixels differ from the background)")
    expect(colours > 20, f"the picture shows coloured discs ({colours} colours)")

sys.stdout.flush()
# os._exit, not sys.exit: ParaView 5.11 under Xvfb dies with GLXBadContext while tearing its window
# down after everything is done (not a reading or rendering failure); the verdict is ours.
os._exit(1 if failures else 0)
