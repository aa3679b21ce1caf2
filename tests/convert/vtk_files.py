#!/usr/bin/python3
# vtk_files.py DIR: the 4 x 3 x 5 test pattern (value 1 + i + 10 j + 100 k, x fastest) written by VTK's own
# writers in every layout brume reads: legacy .vtk (ASCII, binary), XML .vti (ascii, inline base64,
# appended raw and base64; uncompressed and zlib; 32- and 64-bit headers) and MetaImage (.mhd + .raw,
# .mha, compressed). DIR/expect.txt lists each file with the placement VTK gives it: 12 numbers, the
# voxel-to-world matrix's columns (i, j, k steps, then the first voxel's position). DIR/extent.txt the same
# for images whose extent starts at (3, -2, 5), not 0: legacy .vtk as VTK writes them by default (DIMENSIONS,
# the origin moved to the extent's first point) and with an EXTENT line, and .vti (WholeExtent and the
# piece's Extent), each placed as VTK's own reader places the file it reads back.
import sys, os
import vtk

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
NX, NY, NZ = 4, 3, 5
origin, spacing = (1.5, -2.0, 3.25), (0.7, 1.3, 2.1)

def image(direction=None, start=(0, 0, 0)):
    img = vtk.vtkImageData()
    img.SetExtent(start[0], start[0] + NX - 1, start[1], start[1] + NY - 1, start[2], start[2] + NZ - 1)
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

# An extent from (3, -2, 5). The expected placement is VTK's: the file read back with VTK's reader, point
# (i, j, k) of its array at GetPoint(i + NX (j + NY k)); checked here against the closed form VTK documents,
# Origin + Direction (Spacing * (extent start + (i, j, k))).
start = (3, -2, 5)
def vtk_placement(name, reader, direction=(1, 0, 0, 0, 1, 0, 0, 0, 1)):
    reader.SetFileName(os.path.join(out, name))
    reader.Update()
    img = reader.GetOutput()
    assert img.GetDimensions() == (NX, NY, NZ), name
    point = lambda i, j, k: img.GetPoint(i + NX * (j + NY * k))
    for k in range(NZ):
        for j in range(NY):
            for i in range(NX):
                ijk = (start[0] + i, start[1] + j, start[2] + k)
                want = [origin[r] + sum(direction[3 * r + a] * spacing[a] * ijk[a] for a in range(3)) for r in range(3)]
                got = point(i, j, k)
                assert max(abs(got[r] - want[r]) for r in range(3)) < 1e-9, (name, i, j, k, got, want)
    p0 = point(0, 0, 0)
    cols = []
    for step in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
        p = point(*step)
        cols += [p[r] - p0[r] for r in range(3)]
    extent.append(name + " " + " ".join(repr(float(v)) for v in cols + list(p0)))

extent = []
for write_extent in (False, True):
    name = "extent-legacy-%s.vtk" % ("extent" if write_extent else "dimensions")
    w = vtk.vtkStructuredPointsWriter()
    w.SetInputData(image(start=start))
    w.SetFileName(os.path.join(out, name))
    w.SetFileTypeToBinary()
    w.SetWriteExtent(write_extent)
    w.Write()
    vtk_placement(name, vtk.vtkStructuredPointsReader())
for mode in ("ascii", "appended-raw"):
    name = "extent-xml-%s.vti" % mode
    w = vtk.vtkXMLImageDataWriter()
    w.SetInputData(image(rot, start))
    w.SetFileName(os.path.join(out, name))
    w.SetCompressorTypeToNone()
    if mode == "ascii":
        w.SetDataModeToAscii()
    else:
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(False)
    w.Write()
    vtk_placement(name, vtk.vtkXMLImageDataReader(), rot)
with open(os.path.join(out, "extent.txt"), "w") as f:
    f.write("\n".join(extent) + "\n")
