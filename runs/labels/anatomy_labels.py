#!/usr/bin/python3
"""A label map from a real image: the anatomical MRI shipped in Debian's python3-nibabel test data
(anatomical.nii: 33 x 41 x 25 voxels of 2 mm, int16, LAS axes), thresholded into two tissues.

    /usr/bin/python3 runs/labels/anatomy_labels.py OUT.nii.gz [--image PATH] [--low 6000] [--high 9724]

Voxels below `low` are empty (label 0), from `low` to `high` label 1, above `high` label 2 (the
two modes of the intensity histogram above the background). Only the largest face-connected
piece is kept, so that the body is one piece held by its bottom face. The labels are written as
uint8 NIfTI-1 with the image's own affine and units, so that mss reads the voxel size and axes
from the header (the LAS image becomes a RAS lattice: axes "-i+j+k" in summary.json).
"""
import argparse
import collections

import nibabel
import numpy as np

IMAGE = "/usr/lib/python3/dist-packages/nibabel/tests/data/anatomical.nii"


def largest_component(mask):
    """The largest 6-connected component of a boolean 3-D array (breadth-first, no SciPy)."""
    component = np.zeros(mask.shape, dtype=np.int32)
    sizes = [0]
    steps = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    for start in zip(*np.nonzero(mask)):
        if component[start]:
            continue
        sizes.append(0)
        name = len(sizes) - 1
        component[start] = name
        queue = collections.deque([start])
        while queue:
            point = queue.popleft()
            sizes[name] += 1
            for step in steps:
                q = tuple(p + s for p, s in zip(point, step))
                if all(0 <= q[d] < mask.shape[d] for d in range(3)) and mask[q] and not component[q]:
                    component[q] = name
                    queue.append(q)
    return component == int(np.argmax(sizes))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out")
    parser.add_argument("--image", default=IMAGE)
    parser.add_argument("--low", type=float, default=6000)
    parser.add_argument("--high", type=float, default=9724)
    args = parser.parse_args()
    image = nibabel.load(args.image)
    values = np.asarray(image.dataobj, dtype=float)
    labels = np.zeros(values.shape, dtype=np.uint8)
    labels[values >= args.low] = 1
    labels[values > args.high] = 2
    labels[~largest_component(labels > 0)] = 0
    out = nibabel.Nifti1Image(labels, image.affine)
    out.header.set_xyzt_units(*image.header.get_xyzt_units())
    out.header.set_data_dtype(np.uint8)
    nibabel.save(out, args.out)
    counts = {int(k): int(v) for k, v in zip(*np.unique(labels, return_counts=True))}
    print("%s: %s voxels of %s mm, axes %s, voxels per label %s" % (
        args.out, "x".join(map(str, labels.shape)), "x".join("%g" % z for z in image.header.get_zooms()),
        "".join(nibabel.aff2axcodes(image.affine)), counts))


if __name__ == "__main__":
    main()
