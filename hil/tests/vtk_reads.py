"""Opens the ParaView series of `peristalsis simulate --vtk DIR` with VTK's own XML reader, the one
ParaView reads .vtu files with, and checks it against the scene (run by hil/tests/viz.rs).

The .pvd collection is ParaView's format (its reader is not in the `vtk` wheel), so its DataSet
entries are read with ElementTree, as ParaView's PVD reader does: `timestep` and `file` of each.

    usage: python vtk_reads.py DIR RINGS PER_RING DT EVERY FRAMES ARRAY,ARRAY,...
"""
import os
import sys
import xml.etree.ElementTree as ET

from vtkmodules.vtkCommonDataModel import VTK_QUAD, VTK_VERTEX
from vtkmodules.vtkCommonCore import VTK_DOUBLE, VTK_INT
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

directory, rings, per_ring, dt, every, frames, arrays = sys.argv[1:]
rings, per_ring, every, frames, dt = int(rings), int(per_ring), int(every), int(frames), float(dt)
arrays = arrays.split(",")
points, quads = rings * per_ring + 1, (rings - 1) * per_ring

collection = ET.parse(os.path.join(directory, "episode.pvd")).getroot()
assert collection.get("type") == "Collection", collection.attrib
entries = collection.find("Collection").findall("DataSet")
assert len(entries) == frames, len(entries)
times = [float(e.get("timestep")) for e in entries]
expected = [k * every * dt for k in range(frames)]
assert all(abs(t - e) < 1e-12 for t, e in zip(times, expected)), (times, expected)

for entry in entries:
    path = os.path.join(directory, entry.get("file"))
    problems = []
    reader = vtkXMLUnstructuredGridReader()
    for event in ("ErrorEvent", "WarningEvent"):
        reader.AddObserver(event, lambda _obj, name: problems.append(name))
    reader.SetFileName(path)
    reader.Update()
    assert not problems and reader.GetErrorCode() == 0, (path, problems, reader.GetErrorCode())
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == points, (path, grid.GetNumberOfPoints())
    assert grid.GetNumberOfCells() == quads + 1, (path, grid.GetNumberOfCells())
    types = [grid.GetCellType(c) for c in range(grid.GetNumberOfCells())]
    assert types.count(VTK_QUAD) == quads and types[-1] == VTK_VERTEX, path
    bolus = grid.GetCell(quads)
    assert bolus.GetNumberOfPoints() == 1 and bolus.GetPointId(0) == points - 1, path

    data = grid.GetPointData()
    names = [data.GetArrayName(i) for i in range(data.GetNumberOfArrays())]
    assert names == arrays, (path, names)
    for name in names:
        array = data.GetArray(name)
        width = 3 if name in ("displacement", "velocity") else 1
        kind = VTK_INT if name in ("ring", "contracting") else VTK_DOUBLE
        assert array.GetNumberOfTuples() == points, (path, name)
        assert array.GetNumberOfComponents() == width, (path, name)
        assert array.GetDataType() == kind, (path, name, array.GetDataTypeAsString())
    assert data.GetScalars().GetName() == "ring" and data.GetVectors().GetName() == "displacement"
    ring = data.GetArray("ring")
    assert ring.GetValue(per_ring) == 1 and ring.GetValue(points - 1) == -1, path
    kind = grid.GetCellData().GetArray("kind")
    assert [int(kind.GetValue(c)) for c in range(quads + 1)] == [0] * quads + [1], path

print(f"vtk reads {len(entries)} frames of {points} points, times {times}")
