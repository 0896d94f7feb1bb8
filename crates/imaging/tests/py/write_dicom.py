"""Writes small CT series with pydicom, as users' tools do.

usage: write_dicom.py OUT_DIR [--missing] [--second-series]
One series of 3 slices of 4 rows x 5 columns, oblique orientation, slices written in
shuffled order with unrelated file names, int16 pixels with RescaleSlope 1 and
RescaleIntercept -1024. Pixel (row r, column c) of slice k holds 10*c + 100*r + 1000*k
(stored), so the HU is that minus 1024. The geometry is printed as JSON on stdout.
--missing drops the middle slice; --second-series adds another series in the same folder.
"""
import json
import sys

import numpy as np
import pydicom
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

out = sys.argv[1]
missing = "--missing" in sys.argv
second = "--second-series" in sys.argv

CT = "1.2.840.10008.5.1.4.1.1.2"
rows, cols, nz = 4, 5, 3
c, s = np.cos(np.radians(25)), np.sin(np.radians(25))
row_dir = np.array([c, s, 0.0])          # direction of increasing column index
col_dir = np.array([-s, c, 0.0])         # direction of increasing row index
normal = np.cross(row_dir, col_dir)
spacing = (0.7, 0.6)                     # (between rows, between columns)
dz = 2.0
origin = np.array([-30.0, 40.0, -75.0])


def write_series(uid, order, prefix, offset=0):
    for n, k in enumerate(order):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CT
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = FileDataset(None, {}, file_meta=meta, preamble=b"\0" * 128)
        ds.SOPClassUID = CT
        ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
        ds.Modality = "CT"
        ds.SeriesInstanceUID = uid
        ds.StudyInstanceUID = "1.2.3.4"
        ds.SeriesDescription = prefix
        ds.InstanceNumber = k + 1
        pos = origin + k * dz * normal
        ds.ImagePositionPatient = [float(x) for x in pos]
        ds.ImageOrientationPatient = [float(x) for x in list(row_dir) + list(col_dir)]
        ds.PixelSpacing = list(spacing)
        ds.SliceThickness = dz
        ds.Rows, ds.Columns = rows, cols
        ds.SamplesPerPixel = 1
        ds.PhotometricInterpretation = "MONOCHROME2"
        ds.BitsAllocated = 16
        ds.BitsStored = 16
        ds.HighBit = 15
        ds.PixelRepresentation = 1
        ds.RescaleSlope = 1
        ds.RescaleIntercept = -1024
        r, cc = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
        px = (10 * cc + 100 * r + 1000 * k + offset).astype(np.int16)
        ds.PixelData = px.tobytes()
        ds.save_as(f"{out}/{prefix}_{n:03d}.dcm", enforce_file_format=True)


order = [2, 0, 1] if not missing else [2, 0, 3]
write_series("1.2.826.0.1.3680043.8.498.1", order, "IMG")
if second:
    write_series("1.2.826.0.1.3680043.8.498.2", [0, 1, 2], "OTHER", offset=5)
with open(f"{out}/notes.txt", "w") as f:
    f.write("not a DICOM file\n")
print(json.dumps({
    "origin": origin.tolist(), "row_dir": row_dir.tolist(), "col_dir": col_dir.tolist(),
    "normal": normal.tolist(), "spacing": list(spacing), "dz": dz,
}))
