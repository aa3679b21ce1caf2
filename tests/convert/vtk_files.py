#!/usr/bin/python3
# vtk_files.py DIR: the 4 x 3 x 5 test pattern (value 1 + i + 10 j + 100 k, x fastest) written by VTK's own
# writers in every layout brume reads: legacy .vtk (ASCII, binary), XML .vti (ascii, inline base64,
# appended raw and base64; uncompressed and zlib; 32- and 64-bit headers) and MetaImage (.mhd + .raw,
# .mha, compressed). DIR/expect.txt lists each file with the placement VTK gives it: 12 numbers, the
# voxel-to-world matrix's columns (i, j, k steps, then the first voxel's position).
import sys, os
import vtk

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
NX, NY, NZ = 4, 3, 5
origin, spacing = (1.5, -2.0, 3.25), (0.7, 1.3, 2.1)

def image(direction=None):
    img = vtk.vtkImageData()
    img.SetDimensions(NX, NY, NZ)
    img.SetOrigin(*origin)
    img.SetSpacing(*spacing)
    if direction is not None:
        img.SetDirectionMatrix(*direction)
    a = vtk.vtkFloatArray()
    a.SetName("density")
    for k in range(NZ):
        for j in range(NY):
            for i in range(NX):
                a.InsertNextValue(1 + i + 10 * j + 100 * k)
    img.GetPointData().SetScalars(a)
    return img

expect = []
def placement(name, direction=(1, 0, 0, 0, 1, 0, 0, 0, 1)):
    # world = origin + D * (spacing * ijk), D row-major
    cols = []
    for a in range(3):
        cols += [direction[3 * r + a] * spacing[a] for r in range(3)]
    expect.append(name + " " + " ".join(repr(float(v)) for v in cols + list(origin)))

for mode in ("ascii", "binary"):
    w = vtk.vtkStructuredPointsWriter()
    w.SetInputData(image())
    w.SetFileName(os.path.join(out, "legacy-%s.vtk" % mode))
    w.SetFileTypeToASCII() if mode == "ascii" else w.SetFileTypeToBinary()
    w.Write()
    placement("legacy-%s.vtk" % mode)

# A rotation about z by 30 degrees with a reflection of y folded in: a direction that is not the identity.
import math
c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
rot = (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
for mode in ("ascii", "binary", "appended-raw", "appended-base64"):
    for zlib in (False, True):
        for header64 in (False, True):
            if mode == "ascii" and (zlib or header64):
                continue
            name = "xml-%s%s%s.vti" % (mode, "-zlib" if zlib else "", "-h64" if header64 else "")
            w = vtk.vtkXMLImageDataWriter()
            w.SetInputData(image(rot))
            w.SetFileName(os.path.join(out, name))
            if mode == "ascii":
                w.SetDataModeToAscii()
            elif mode == "binary":
                w.SetDataModeToBinary()
            else:
                w.SetDataModeToAppended()
                w.SetEncodeAppendedData(mode == "appended-base64")
            if zlib:
                w.SetCompressorTypeToZLib()
                w.SetBlockSize(64)  # several blocks for 240 bytes
            else:
                w.SetCompressorTypeToNone()
            if header64:
                w.SetHeaderTypeToUInt64()
            w.Write()
            placement(name, rot)

for name, compress in (("meta.mhd", False), ("meta-z.mhd", True), ("meta.mha", False), ("meta-z.mha", True)):
    w = vtk.vtkMetaImageWriter()
    w.SetInputData(image())
    w.SetFileName(os.path.join(out, name))
    w.SetCompression(compress)
    w.Write()
    placement(name)

with open(os.path.join(out, "expect.txt"), "w") as f:
    f.write("\n".join(expect) + "\n")
