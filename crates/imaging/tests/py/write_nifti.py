"""Writes small NIfTI volumes with nibabel, as users' tools do.

usage: write_nifti.py OUT_DIR
  sform.nii.gz  int16, scl_slope 2, scl_inter -1024, oblique sform (code 2), qform code 0
  qform.nii     float32, qform only (code 1, with a flip: qfac -1), sform code 0
Voxel (i, j, k) holds the HU value 10*i + 100*j + 1000*k - 1024 (so decoding and axis
order are checked); the affines are printed as JSON on stdout.
"""
import json
import sys

import nibabel as nib
import numpy as np

out = sys.argv[1]
nx, ny, nz = 5, 4, 3
i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
hu = 10.0 * i + 100.0 * j + 1000.0 * k - 1024.0

# oblique sform: rotation about z by 30 degrees, spacing 0.8, 0.9, 2.5 mm, origin offset
c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
aff = np.eye(4)
aff[:3, :3] = rot @ np.diag([0.8, 0.9, 2.5])
aff[:3, 3] = [-40.0, 25.0, 110.0]
stored = np.round((hu + 1024.0) / 2.0).astype(np.int16)
img = nib.Nifti1Image(stored, aff)
img.header.set_slope_inter(2.0, -1024.0)
img.set_sform(aff, code=2)
img.set_qform(None, code=0)
nib.save(img, f"{out}/sform.nii.gz")

aff2 = np.diag([1.5, 1.25, -2.0, 1.0])
aff2[:3, 3] = [10.0, -20.0, 30.0]
img2 = nib.Nifti1Image(hu.astype(np.float32), aff2)
img2.set_qform(aff2, code=1)
img2.set_sform(None, code=0)
nib.save(img2, f"{out}/qform.nii")

print(json.dumps({"sform": aff.tolist(), "qform": aff2.tolist()}))
