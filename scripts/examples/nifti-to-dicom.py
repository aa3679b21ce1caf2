#!/usr/bin/python3
# nifti-to-dicom.py IN.nii.gz OUTDIR: an 8-bit NIfTI-1 volume (the mricron ch2 template) as a DICOM series of
# axial MR slices, in file names that do not follow the slice order, placed in LPS as the NIfTI is in RAS:
# the example input of docs/convert.md (Debian ships no DICOM series).
import gzip, struct, sys, os
import numpy as np, pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid
src, out = sys.argv[1], sys.argv[2]
raw = gzip.open(src).read()
dims = struct.unpack('<8h', raw[40:56]); dt = struct.unpack('<h', raw[70:72])[0]; pix = struct.unpack('<8f', raw[76:108]); off = int(struct.unpack('<f', raw[108:112])[0])
nx, ny, nz = dims[1:4]
vol = np.frombuffer(raw[off:off + nx*ny*nz], dtype=np.uint8).reshape(nz, ny, nx)
os.makedirs(out, exist_ok=True)
series, study = generate_uid(), generate_uid()
for k in range(nz):
    meta = FileMetaDataset(); meta.MediaStorageSOPClassUID = pydicom.uid.MRImageStorage; meta.MediaStorageSOPInstanceUID = generate_uid(); meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset(); ds.file_meta = meta; ds.SOPClassUID = meta.MediaStorageSOPClassUID; ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "MR"; ds.SeriesInstanceUID = series; ds.StudyInstanceUID = study; ds.SeriesDescription = "ch2 template as axial slices"
    ds.SamplesPerPixel = 1; ds.PhotometricInterpretation = "MONOCHROME2"; ds.Rows, ds.Columns = ny, nx
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
    # NIfTI RAS (x right... the template: x from -90) to DICOM LPS: x and y negate.
    ds.ImageOrientationPatient = ["-1", "0", "0", "0", "-1", "0"]
    ds.ImagePositionPatient = ["90", "126", "%g" % (-72 + k * pix[3])]
    ds.PixelSpacing = ["%g" % pix[2], "%g" % pix[1]]
    ds.PixelData = vol[k].astype(np.uint16).tobytes(); ds.InstanceNumber = k + 1
    ds.is_little_endian, ds.is_implicit_VR = True, False
    ds.save_as(os.path.join(out, "IM%04d" % ((k * 37) % nz)), write_like_original=False)
