# A real segmentation: the MRI in python3-nibabel's test data thresholded into two tissues by
# runs/labels/anatomy_labels.py (labels 1 and 2, 2 mm voxels, read from the NIfTI header),
# settling under gravity on its bottom face. Soft tissue, nearly incompressible; label 2 stiffer
# and denser than label 1. The default integrator (implicit_volume, summary.json says why).
#   /usr/bin/python3 runs/labels/anatomy_labels.py output/anatomy_labels.nii.gz
#   mpirun -n 2 build/mss run runs/labels/anatomy.yaml
problem: dynamic
lattice:
  labels: output/anatomy_labels.nii.gz
material:
  E: 8e3
  nu: 0.49
  density: 1040
  label:
    1:
      E: 8e3
    2:
      E: 20e3
      density: 1060
gravity: 0,0,-9.81
bc:
  z0: fixed
damping_mass: 20
ts_max_time: 0.3
output_interval: 0.05
output_dir: output/anatomy
