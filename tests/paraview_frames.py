# Run with pvpython: reads DIR/frames.xdmf with ParaView's XDMF reader and checks it against the
# simulation's own records: cell and point counts (summary.json), the number of time steps and
# their times (history.csv), and the last frame's positions and V/V0 field (final.h5, and the
# volume in history.csv).
import csv
import json
import os
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import XDMFReader
from vtkmodules.util.numpy_support import vtk_to_numpy

directory = sys.argv[1]
with open(os.path.join(directory, "summary.json")) as f:
    summary = json.load(f)
with open(os.path.join(directory, "history.csv")) as f:
    history = list(csv.DictReader(f))
reader = XDMFReader(FileNames=[os.path.join(directory, "frames.xdmf")])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
reader.UpdatePipeline(times[-1])
grid = servermanager.Fetch(reader)
points = vtk_to_numpy(grid.GetPoints().GetData())
volume_ratio = vtk_to_numpy(grid.GetCellData().GetArray("volume_ratio"))
with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
    final_positions = f["position"][...]
spacing_volume = summary["volume_initial"] / summary["cells"]
checks = {
    "cells": grid.GetNumberOfCells() == summary["cells"],
    "points": grid.GetNumberOfPoints() == summary["particles"],
    "time steps": len(times) == len(history),
    "times": np.allclose(times, [float(row["time"]) for row in history], rtol=0, atol=1e-12),
    "final time": abs(times[-1] - summary["time"]) < 1e-12,
    "last positions = final.h5": np.abs(points - final_positions).max() <= 1e-12 * np.abs(final_positions).max(),
    "sum V/V0 * V0 = volume": abs(volume_ratio.sum() * spacing_volume - float(history[-1]["volume"]))
    <= 1e-12 * summary["volume_initial"],
}
print("ParaView read %d cells, %d points, %d time steps (%.4g .. %.4g s)"
      % (grid.GetNumberOfCells(), grid.GetNumberOfPoints(), len(times), times[0], times[-1]))
for name, ok in checks.items():
    print("  %-28s %s" % (name, "ok" if ok else "FAILED"))
print("PASSED" if all(checks.values()) else "FAILED")
sys.exit(0 if all(checks.values()) else 1)
