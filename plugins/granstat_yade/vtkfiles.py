"""YADE's VTK files, read with Kitware's ``vtk`` package (an optional dependency: ``pip install granstat[yade]``).

``meshio`` (5.3.5, checked on these files) does not read legacy POLYDATA
(what ``export.VTKExporter`` writes: "Only VTK 'UNSTRUCTURED_GRID', ...
supported (not POLYDATA)") nor ``.vtp`` (no such format), and reads
``.vtu`` only, so the reader is ``vtk`` itself:
``vtkGenericDataObjectReader`` (legacy ``.vtk``, every SCALARS/VECTORS
array read), ``vtkXMLPolyDataReader`` (``.vtp``) and
``vtkXMLUnstructuredGridReader`` (``.vtu``).  What YADE writes:

* ``VTKExporter.exportSpheres(what=...)``: POLYDATA, a point per sphere
  (its centre), point data ``radius`` and what ``what`` asked for (``id``,
  ``mass``...);
* ``VTKExporter.exportInteractions(what=...)``: POLYDATA, two points per
  interaction (the positions of id1 and id2; a wall's reference point),
  a LINE each, cell data from ``what`` (``normalForce``, ``shearForce``,
  ``fn``, ``normal``, ``penetrationDepth``, ``id1``, ``id2``...);
* ``VTKExporter.exportContactPoints(what=...)``: POLYDATA, a point per
  contact (the contact point), point data from ``what``;
* ``VTKRecorder`` ``'spheres'``: ``.vtu``, a point per sphere, ``radii``
  (and ``ids`` with the ``'ids'`` recorder);
* ``VTKRecorder`` ``'intr'``: ``.vtp``, a point per body (index = body id),
  a LINE per sphere–sphere interaction between the two bodies, cell data
  ``forceN`` (|Fn|) and ``absForceT`` (the absolute values of the shear
  force's components).
"""

from __future__ import annotations

import mmap
import os

import numpy as np

from granstat.errors import InputError
from granstat.sources.reading import not_a_file
from granstat_yade._kernels import count_data_numbers

__all__ = ["read_vtk", "VtkContents"]


class VtkContents:
    """What a VTK file holds: ``points`` (n, 3), ``lines`` (m, 2) point indices or None, point and cell arrays."""

    def __init__(self, path, points, lines, point_data, cell_data):
        self.path = path
        self.points = points
        self.lines = lines
        self.point_data = point_data
        self.cell_data = cell_data

    @property
    def kind(self) -> str:
        """``"intr"`` (VTKRecorder interactions), ``"interactions"``, ``"contact_points"`` or ``"spheres"``."""
        if self.lines is not None and len(self.lines) and "forceN" in self.cell_data:
            return "intr"
        if self.lines is not None and len(self.lines):
            return "interactions"
        if "normalForce" in self.point_data or "id1" in self.point_data:
            return "contact_points"
        if "radius" in self.point_data or "radii" in self.point_data:
            return "spheres"
        return "unknown"

    def arrays(self) -> str:
        names = sorted(self.point_data) + sorted(self.cell_data)
        return ", ".join(names) or "none"


def _vtk():
    try:
        import vtk  # noqa: F401
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError:
        raise InputError("reading YADE's VTK files needs the 'vtk' package: pip install 'granstat[yade]' "
                         "(or pip install vtk)", parameter="path") from None
    import vtk

    return vtk, vtk_to_numpy


def _arrays(data, vtk_to_numpy) -> dict[str, np.ndarray]:
    out = {}
    for k in range(data.GetNumberOfArrays()):
        array = data.GetArray(k)
        if array is None:
            continue
        out[data.GetArrayName(k)] = np.asarray(vtk_to_numpy(array), dtype=np.float64)
    return out


def read_vtk(path: str) -> VtkContents:
    """Read one legacy ``.vtk``, ``.vtp`` or ``.vtu`` file; an unreadable or empty file is an InputError."""
    path = os.fspath(path)
    problem = not_a_file(path)
    if problem is not None:
        raise InputError(problem, file=path)
    if os.path.getsize(path) == 0:
        raise InputError("the file is empty", file=path)
    vtk, vtk_to_numpy = _vtk()
    lower = path.lower()
    if lower.endswith(".vtp"):
        reader = vtk.vtkXMLPolyDataReader()
    elif lower.endswith(".vtu"):
        reader = vtk.vtkXMLUnstructuredGridReader()
    else:
        reader = vtk.vtkGenericDataObjectReader()
        reader.ReadAllScalarsOn()
        reader.ReadAllVectorsOn()
        reader.ReadAllNormalsOn()
        reader.ReadAllFieldsOn()
    errors = _ErrorCatcher(vtk)
    reader.AddObserver("ErrorEvent", errors.observer)
    reader.SetFileName(path)
    shown = vtk.vtkObject.GetGlobalWarningDisplay()
    vtk.vtkObject.GlobalWarningDisplayOff()  # VTK would print its errors to stderr: they become the InputError
    try:
        reader.Update()
    finally:
        vtk.vtkObject.SetGlobalWarningDisplay(shown)
    output = reader.GetOutput()
    if errors.messages or output is None:
        text = " ".join(" ".join(errors.messages).split())[:300] or "no data set in the file"
        raise InputError(f"not a readable VTK file: {text}", file=path)
    points_vtk = output.GetPoints() if hasattr(output, "GetPoints") else None  # a bare vtkDataObject: no data
    points = (np.asarray(vtk_to_numpy(points_vtk.GetData()), dtype=np.float64).reshape(-1, 3)
              if points_vtk is not None else np.zeros((0, 3)))
    if points.shape[0] == 0:
        raise InputError("no points read: not a VTK data file, or one cut short (a broken XML file reads as empty)",
                         file=path)
    lines = None
    if hasattr(output, "GetLines") and output.GetLines() is not None and output.GetNumberOfLines():
        cells = output.GetLines()
        offsets = np.asarray(vtk_to_numpy(cells.GetOffsetsArray()), dtype=np.int64)
        connectivity = np.asarray(vtk_to_numpy(cells.GetConnectivityArray()), dtype=np.int64)
        if not np.all(np.diff(offsets) == 2):
            raise InputError("an interaction line must join exactly two points", file=path)
        lines = connectivity.reshape(-1, 2)
    contents = VtkContents(path, points, lines, _arrays(output.GetPointData(), vtk_to_numpy),
                           _arrays(output.GetCellData(), vtk_to_numpy))
    if not lower.endswith((".vtp", ".vtu")):
        _check_legacy_complete(path, contents)
    n_points, n_cells = points.shape[0], output.GetNumberOfCells()
    for name, values in contents.point_data.items():
        if values.shape[0] != n_points:
            raise InputError(f"point array {name!r} has {values.shape[0]} values for {n_points} points (a file cut "
                             f"short?)", file=path, column=name)
    for name, values in contents.cell_data.items():
        if values.shape[0] != n_cells:
            raise InputError(f"cell array {name!r} has {values.shape[0]} values for {n_cells} cells (a file cut "
                             f"short?)", file=path, column=name)
    return contents


def _check_legacy_complete(path: str, contents: VtkContents) -> None:
    """Refuse a legacy ASCII file with fewer numbers than its arrays declare.

    VTK's legacy reader does not report a file cut short: it returns the
    declared number of values, the missing ones uninitialised.  The data
    lines of an ASCII file (after the four header lines, the lines that
    start like a number) must hold exactly the numbers of the points, the
    lines' connectivity and every array (counted in one pass, eight bytes
    a step, by :func:`granstat_yade._kernels.count_data_numbers`).
    """
    with open(path, "rb") as handle:
        head = handle.read(512).split(b"\n")
    if len(head) < 3 or head[2].strip().upper() != b"ASCII":
        return
    expected = contents.points.size + sum(v.size for v in contents.point_data.values())
    expected += sum(v.size for v in contents.cell_data.values())
    if contents.lines is not None:
        expected += contents.lines.size + contents.lines.shape[0]  # "2 a b" per line
    with open(path, "rb") as handle:  # mapped, not copied (read_vtk refused an empty file)
        data = np.frombuffer(mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ), dtype=np.uint8)
    found, last_line = count_data_numbers(data, 4)
    if found < expected:
        raise InputError(f"the file holds {found} numbers where its header declares {expected}: a file cut short",
                         file=path, line=max(4, int(last_line)) + 1)


class _ErrorCatcher:
    """A VTK observer that keeps the reader's error messages (raised as one InputError, not printed)."""

    def __init__(self, vtk):
        self.messages: list[str] = []

        def keep(caller, event, message=None):
            self.messages.append(str(message or f"{event} from {caller.GetClassName()}"))

        keep.CallDataType = vtk.VTK_STRING
        self.observer = keep
