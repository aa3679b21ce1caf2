#!/usr/bin/python3
# dicom_files.py DIR: DICOM files with known placement, written with pydicom, for convert_tests:
#  DIR/series/   a CT series of 5 slices of the 4 x 3 x 5 test pattern (value 1 + i + 10 j + 100 k), oblique
#                (rotated rows and columns) and tilted (slices stepping off their normal), slope 0.5 and
#                intercept -1024, file names in an order the positions do not follow; and a second series
#                (an MR of 2 slices) in the same folder;
#  DIR/gap/      a series with a missing slice;
#  DIR/mpeg2.dcm an image in a transfer syntax GDCM cannot decode (MPEG-2);
#  DIR/dose.dcm  a multi-frame RT dose of the pattern, 5 frames at Grid Frame Offsets 0, 2.5, ... mm, Dose
#                Grid Scaling 0.01;
#  DIR/dose-*.dcm RT doses whose frames are not at 0, 2.5, ... along +z: oblique with offsets decreasing from
#                0 (relative), and axial with offsets that are the frames' z (absolute), decreasing and
#                increasing; DIR/doses.txt gives each one's row and column steps and every frame's first voxel
#                from the standard's definition (PS3.3 C.8.8.3.2);
# and DIR/expect.txt: each input, its voxel-to-world matrix's columns (12 numbers), slope and intercept.
import os, sys
import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

out = sys.argv[1]
NX, NY, NZ = 4, 3, 5
pattern = np.array([[[1 + i + 10 * j + 100 * k for i in range(NX)] for j in range(NY)] for k in range(NZ)], dtype=np.float64)

def base(sop_class, modality, series_uid, study_uid):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = sop_class
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = sop_class
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = modality
    ds.SeriesInstanceUID = series_uid
    ds.StudyInstanceUID = study_uid
    ds.PatientName = "Test^Pattern"
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.Rows, ds.Columns = NY, NX
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 16, 15
    ds.is_little_endian, ds.is_implicit_VR = True, False
    return ds

def fmt(v):
    return "%.10g" % v

study = generate_uid()
expect = []
# Rows run along r, columns along c (orthonormal, rotated about z then x); spacing 0.7 between columns,
# 1.3 between rows; the slices step by `step`, not parallel to the normal (a 10 degree tilt).
c30, s30 = np.cos(np.pi / 6), np.sin(np.pi / 6)
rx = np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
r = rx @ np.array([c30, s30, 0.0])
c = rx @ np.array([-s30, c30, 0.0])
normal = np.cross(r, c)
step = 2.1 * normal + 2.1 * np.tan(np.radians(10)) * c
first = np.array([-20.5, 10.25, 33.0])
col_spacing, row_spacing = 0.7, 1.3
slope, intercept = 0.5, -1024.0

def write_series(folder, ks, names, series_uid, modality="CT"):
    os.makedirs(folder, exist_ok=True)
    for k, name in zip(ks, names):
        ds = base(pydicom.uid.CTImageStorage, modality, series_uid, study)
        ds.PixelRepresentation = 1
        ds.ImageOrientationPatient = [fmt(v) for v in list(r) + list(c)]
        ds.ImagePositionPatient = [fmt(v) for v in first + k * step]
        ds.PixelSpacing = [fmt(row_spacing), fmt(col_spacing)]  # between rows, between columns
        ds.RescaleSlope, ds.RescaleIntercept = fmt(slope), fmt(intercept)
        stored = ((pattern[k] - intercept) / slope).astype(np.int16)  # values = stored * slope + intercept
        ds.PixelData = stored.tobytes()
        ds.InstanceNumber = k + 1
        ds.save_as(os.path.join(folder, name), write_like_original=False)

ct = generate_uid()
write_series(os.path.join(out, "series"), range(NZ), ["z%d.dcm" % ((k * 3) % NZ) for k in range(NZ)], ct)
mr = generate_uid()
write_series(os.path.join(out, "series"), [0, 1], ["mr-a.dcm", "mr-b.dcm"], mr, "MR")
write_series(os.path.join(out, "gap"), [0, 1, 3, 4], ["a.dcm", "b.dcm", "c.dcm", "d.dcm"], generate_uid())

# The values read back are the pattern itself (stored * slope + intercept); the placement:
cols = list(r * col_spacing) + list(c * row_spacing) + list(step) + list(first)
expect.append("series " + " ".join(fmt(v) for v in cols) + " 1 0")

# RT dose: frames along the normal at the offsets, Dose Grid Scaling 0.01 (values are stored * 0.01).
ds = base(pydicom.uid.RTDoseStorage, "RTDOSE", generate_uid(), study)
ds.PixelRepresentation = 0
ds.BitsAllocated, ds.BitsStored, ds.HighBit = 32, 32, 31
ds.NumberOfFrames = NZ
ds.FrameIncrementPointer = (0x3004, 0x000C)
ds.GridFrameOffsetVector = [fmt(2.5 * k) for k in range(NZ)]
ds.DoseGridScaling = "0.01"
ds.DoseUnits, ds.DoseType, ds.DoseSummationType = "GY", "PHYSICAL", "PLAN"
ds.ImageOrientationPatient = ["1", "0", "0", "0", "1", "0"]
ds.ImagePositionPatient = ["10", "-20", "30"]
ds.PixelSpacing = ["1.5", "2.0"]
ds.PixelData = (pattern * 100).astype(np.uint32).tobytes()
ds.save_as(os.path.join(out, "dose.dcm"), write_like_original=False)
expect.append("dose.dcm 2 0 0 0 1.5 0 0 0 2.5 10 -20 30 1 0")

# PS3.3 C.8.8.3.2, Grid Frame Offset Vector: values vary monotonically; (a) first element 0: offsets along
# the normal row x column from Image Position (Patient), the first frame's position, positive along the
# normal; (b) first element equal to Image Position's z and orientation (1,0,0,0,1,0): each offset is its
# frame's patient z.
def dose_frame(ipp, iop, offsets, k):
    row, col = np.array(iop[:3]), np.array(iop[3:])
    if offsets[0] == 0:
        return np.array(ipp) + offsets[k] * np.cross(row, col)
    assert offsets[0] == ipp[2] and list(iop) == [1, 0, 0, 0, 1, 0], "neither relative nor absolute offsets"
    return np.array([ipp[0], ipp[1], offsets[k]])

doses = []
def write_dose(name, iop, ipp, offsets, pixel_spacing):
    ds = base(pydicom.uid.RTDoseStorage, "RTDOSE", generate_uid(), study)
    ds.PixelRepresentation = 0
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 32, 32, 31
    ds.NumberOfFrames = NZ
    ds.FrameIncrementPointer = (0x3004, 0x000C)
    ds.GridFrameOffsetVector = [fmt(v) for v in offsets]
    ds.DoseGridScaling = "0.01"
    ds.DoseUnits, ds.DoseType, ds.DoseSummationType = "GY", "PHYSICAL", "PLAN"
    ds.ImageOrientationPatient = [fmt(v) for v in iop]
    ds.ImagePositionPatient = [fmt(v) for v in ipp]
    ds.PixelSpacing = [fmt(v) for v in pixel_spacing]  # between rows, between columns
    ds.PixelData = (pattern * 100).astype(np.uint32).tobytes()
    ds.save_as(os.path.join(out, name), write_like_original=False)
    # What the file holds, as read back (decimal strings), placed by the standard.
    back = pydicom.dcmread(os.path.join(out, name))
    iop, ipp = [float(v) for v in back.ImageOrientationPatient], [float(v) for v in back.ImagePositionPatient]
    offsets, ps = [float(v) for v in back.GridFrameOffsetVector], [float(v) for v in back.PixelSpacing]
    steps = list(np.array(iop[:3]) * ps[1]) + list(np.array(iop[3:]) * ps[0])
    frames = [v for k in range(NZ) for v in dose_frame(ipp, iop, offsets, k)]
    doses.append(name + " " + " ".join(repr(float(v)) for v in steps + frames))

write_dose("dose-oblique-down.dcm", list(r) + list(c), list(first), [0, -3, -6, -9, -12], [row_spacing, col_spacing])
write_dose("dose-absolute-down.dcm", [1, 0, 0, 0, 1, 0], [10, -20, 30], [30 - 2.5 * k for k in range(NZ)], [1.5, 2.0])
write_dose("dose-absolute-up.dcm", [1, 0, 0, 0, 1, 0], [10, -20, -30], [-30 + 2.5 * k for k in range(NZ)], [1.5, 2.0])
with open(os.path.join(out, "doses.txt"), "w") as f:
    f.write("\n".join(doses) + "\n")

with open(os.path.join(out, "expect.txt"), "w") as f:
    f.write("\n".join(expect) + "\n")
with open(os.path.join(out, "ct-series.txt"), "w") as f:
    f.write(ct + "\n")

# A transfer syntax GDCM has no codec for (MPEG-2), on pydicom's RLE-compressed MR slice.
src = os.path.join(os.path.dirname(pydicom.__file__), "data", "test_files", "MR_small_RLE.dcm")
if os.path.exists(src):
    d = pydicom.dcmread(src)
    d.file_meta.TransferSyntaxUID = "1.2.840.10008.1.2.4.100"
    d.save_as(os.path.join(out, "mpeg2.dcm"), write_like_original=True)

# Raw implicit little endian with no preamble, no "DICM" and no file meta (as older archives hold), beside
# the same slice with them; and a folder of such files.
def slice_of_pattern(k):
    ds = base(pydicom.uid.CTImageStorage, "CT", generate_uid(), study)
    ds.PixelRepresentation = 0
    ds.ImageOrientationPatient = ["1", "0", "0", "0", "1", "0"]
    ds.ImagePositionPatient = ["5", "-6", fmt(7 + 2.5 * k)]
    ds.PixelSpacing = ["1.25", "0.75"]
    ds.SliceThickness = "2.5"
    ds.PixelData = pattern[k].astype(np.uint16).tobytes()
    return ds
ds = slice_of_pattern(0)
ds.save_as(os.path.join(out, "with-preamble.dcm"), write_like_original=False)
def save_raw(ds, path):
    del ds.file_meta
    ds.preamble = None
    ds.is_little_endian, ds.is_implicit_VR = True, True
    ds.save_as(path, write_like_original=True)
save_raw(slice_of_pattern(0), os.path.join(out, "raw.dcm"))
os.makedirs(os.path.join(out, "rawfolder"), exist_ok=True)
series = generate_uid()
for k in range(3):
    d = slice_of_pattern(k)
    d.SeriesInstanceUID = series
    save_raw(d, os.path.join(out, "rawfolder", "IM%d" % k))

# A cine: frames in time (Frame Increment Pointer = Frame Time), 4 frames 69.47 ms apart.
ds = base("1.2.840.10008.5.1.4.1.1.3.1", "US", generate_uid(), study)  # ultrasound multi-frame
ds.PixelRepresentation = 0
ds.NumberOfFrames = 4
ds.FrameIncrementPointer = (0x0018, 0x1063)
ds.FrameTime = "69.47"
ds.PixelData = np.concatenate([pattern[k] for k in range(4)]).astype(np.uint16).tobytes()
ds.save_as(os.path.join(out, "cine.dcm"), write_like_original=False)
# The shortest cine, two frames, its pointer naming Frame Time Vector.
ds = base("1.2.840.10008.5.1.4.1.1.3.1", "US", generate_uid(), study)
ds.PixelRepresentation = 0
ds.NumberOfFrames = 2
ds.FrameIncrementPointer = (0x0018, 0x1065)
ds.FrameTimeVector = ["0", "33.3"]
ds.PixelData = np.concatenate([pattern[k] for k in range(2)]).astype(np.uint16).tobytes()
ds.save_as(os.path.join(out, "cine2.dcm"), write_like_original=False)

# The orientation phantom of readers_test.cpp (SlicesFollowOnePatientConventionInEveryFormat) as a series
# of axial slices in LPS: rows along +x (the patient's left), columns along +y (posterior), slices along +z;
# pixel (c, r) of slice s at LPS (-9.5 + c, -11.5 + r, -7.5 + s), so RAS x = 9.5 - c, y = 11.5 - r.
def phantom(x, y, z):
    return 10 + (100 if x < -5 and y > 6 and z > 4 else 0) + (50 if x > 5 and y < -6 else 0) + (20 if z < -5 else 0)
series = generate_uid()
os.makedirs(os.path.join(out, "phantom"), exist_ok=True)
for s in range(16):
    ds = base(pydicom.uid.CTImageStorage, "CT", series, study)
    ds.Rows, ds.Columns = 24, 20
    ds.PixelRepresentation = 0
    ds.ImageOrientationPatient = ["1", "0", "0", "0", "1", "0"]
    ds.ImagePositionPatient = ["-9.5", "-11.5", fmt(-7.5 + s)]
    ds.PixelSpacing = ["1", "1"]
    img = np.array([[phantom(9.5 - c, 11.5 - r, -7.5 + s) for c in range(20)] for r in range(24)], dtype=np.uint16)
    ds.PixelData = img.tobytes()
    ds.InstanceNumber = s + 1
    ds.save_as(os.path.join(out, "phantom", "s%02d.dcm" % s), write_like_original=False)
