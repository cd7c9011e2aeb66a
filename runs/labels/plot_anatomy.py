#!/usr/bin/python3
"""Picture of a label-map run: the labels of the middle y-slice of the lattice and the settled
displacement there (from final.h5 and summary.json).

    /usr/bin/python3 runs/labels/plot_anatomy.py output/anatomy [--out docs/images/anatomy_labels.png]

The label map is read back from summary.json's label_image.file and reoriented as mss does (the
closest RAS axes; nibabel's as_closest_canonical for such an image).
"""
import argparse
import json
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import nibabel  # noqa: E402
import numpy as np  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("directory")
    parser.add_argument("--out", default="docs/images/anatomy_labels.png")
    args = parser.parse_args()
    with open(os.path.join(args.directory, "summary.json")) as f:
        summary = json.load(f)
    image = summary["label_image"]
    labels = np.asarray(nibabel.as_closest_canonical(nibabel.load(image["file"])).dataobj)
    cells = np.asarray(image["cells"])
    if tuple(labels.shape) != tuple(cells):
        raise SystemExit("the label map's shape %s differs from the run's cells %s" % (labels.shape, cells))
    h = image["spacing"]
    with h5py.File(os.path.join(args.directory, "final.h5"), "r") as f:
        ids = f["particle_id"][:]
        position = f["position"][:]
    nx, ny = cells[0] + 1, cells[1] + 1
    index = np.stack([ids % nx, (ids // nx) % ny, ids // (nx * ny)], axis=1)
    displacement = np.linalg.norm(position - h * index, axis=1)
    j = cells[1] // 2
    field = np.full((cells[0] + 1, cells[2] + 1), np.nan)
    in_slice = index[:, 1] == j
    field[index[in_slice, 0], index[in_slice, 2]] = displacement[in_slice] * 1e3
    extent = [0, cells[0] * h * 1e3, 0, cells[2] * h * 1e3]
    figure, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    shown = np.ma.masked_equal(labels[:, j, :].T.astype(float), 0)
    axes[0].imshow(shown, origin="lower", extent=extent, cmap=matplotlib.colormaps["Set2"], vmin=0.5, vmax=8.5)
    axes[0].set_title("labels, slice y = %.0f mm (1: E %.0f kPa, 2: E %.0f kPa)" % (
        (j + 0.5) * h * 1e3, summary["labels"]["1"]["E"] / 1e3, summary["labels"]["2"]["E"] / 1e3), fontsize=9)
    shown = axes[1].imshow(field.T, origin="lower", extent=extent, cmap="viridis")
    axes[1].set_title("|u| (mm) at t = %.2f s under gravity, z0 fixed" % summary["time"], fontsize=9)
    figure.colorbar(shown, ax=axes[1])
    for axis in axes:
        axis.set_xlabel("x (mm)")
        axis.set_ylabel("z (mm)")
    figure.suptitle("%s: %d cells of %.0f mm, %d ranks, %s" % (
        os.path.basename(image["file"]), summary["cells"], h * 1e3, summary["ranks"], summary["integrator"]), fontsize=10)
    figure.tight_layout()
    figure.savefig(args.out, dpi=110)
    print("wrote %s" % args.out)


if __name__ == "__main__":
    main()
