"""Opens an XDMF index with ParaView's Xdmf3 reader (run by pvbatch) and checks every time step and array.

Usage: pvbatch tests/regression/paraview_open.py OUTPUT_DIR/fields.xmf
Prints the grid dimensions and each array's range; exits 1 unless the grid lies in the x-y plane and every
output has density, pressure, velocity (3 components) and cell_type on every node.
"""
import sys

from paraview.simple import Xdmf3ReaderT, servermanager

reader = Xdmf3ReaderT(FileName=[sys.argv[1]])
reader.UpdatePipelineInformation()
ok = True
for t in reader.TimestepValues or [0.0]:
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    dims = data.GetDimensions()
    points = data.GetNumberOfPoints()
    names = {}
    for i in range(data.GetPointData().GetNumberOfArrays()):
        a = data.GetPointData().GetArray(i)
        names[a.GetName()] = (a.GetNumberOfComponents(), a.GetNumberOfTuples())
    print(f"t = {t:g}: dims {dims}, arrays {names}")
    ok &= dims[2] == 1 and dims[0] > 1 and dims[1] > 1
    for name, comps in (("density", 1), ("pressure", 1), ("velocity", 3), ("cell_type", 1)):
        ok &= names.get(name) == (comps, points)
print(("1 passed, 0 failed" if ok else "0 passed, 1 failed"))
sys.exit(0 if ok else 1)
