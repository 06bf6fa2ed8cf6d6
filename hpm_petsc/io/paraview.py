"""XDMF indexes that ParaView opens directly: fields.xdmf and particles.xdmf.

Plain XML text that points into the HDF5 files PETSc's viewers wrote (no data is copied):

- fields.xdmf: a Temporal collection, one Uniform grid per saved time (the times of
  fields.h5:/time).  Each grid is a 3DCoRectMesh whose Dimensions, Origin and DxDyDz are
  given slowest-first, as the DMDA Vecs are stored: (z, y, x) C order.  Every time-stepped
  dataset of fields.h5 (n_times, [nz,] [ny,] nx) — u, [v,] w, theta, theta_prime, density —
  is a node-centred Scalar attribute reading one HyperSlab (one time) of it.
- particles.xdmf: a Temporal collection over the particle files written at the same times
  (particles_t*.h5, io.state.write_particles): Polyvertex topology (one vertex per particle;
  the connectivity 0 … n−1 is the one dataset written here, particles_vertices.h5, shared by
  all times), the positions X as the geometry, the velocity (a Vector attribute when it lies
  in the coordinate space) and its components u, [v,] w as scalars, theta, mass and gid.

Axes: the physical directions x, (y,) z map onto ParaView's X, Y, Z in that order, so a 2D
slice (x, z) lies in the X–Y plane and a 1D column along X.  The extra mesh directions are
singleton dimensions (origin 0, spacing 1).
"""
import pathlib
import xml.etree.ElementTree as ET

import h5py
import numpy as np

COMPONENT_NAMES = {1: ("w",), 2: ("u", "w"), 3: ("u", "v", "w")}


def _num(x):
    return repr(float(x))


def _nums(values):
    return " ".join(_num(v) for v in values)


def _dims(shape):
    return " ".join(str(int(n)) for n in shape)


def _number_type(dtype):
    dtype = np.dtype(dtype)
    kind = {"f": "Float", "i": "Int", "u": "UInt"}.get(dtype.kind)
    if kind is None:
        raise ValueError(f"no XDMF number type for {dtype}")
    return dict(NumberType=kind, Precision=str(dtype.itemsize))


def _hdf(parent, file_name, dataset):
    """A DataItem reading the whole of an HDF5 dataset (path relative to the index)."""
    item = ET.SubElement(parent, "DataItem", Dimensions=_dims(dataset.shape), Format="HDF",
                         **_number_type(dataset.dtype))
    item.text = f"{file_name}:{dataset.name}"
    return item


def _xml_ints(parent, rows):
    rows = np.asarray(rows, dtype=np.int64)
    item = ET.SubElement(parent, "DataItem", Dimensions=_dims(rows.shape), Format="XML",
                         NumberType="Int")
    item.text = " ".join(str(int(v)) for v in rows.ravel())
    return item


def _hyperslab(parent, file_name, dataset, start, count, shape):
    """One block of an HDF5 dataset: start and count per dimension, unit stride, read as an
    array of the given shape (the mesh's Dimensions: VTK's XDMF reader wants them equal)."""
    slab = ET.SubElement(parent, "DataItem", ItemType="HyperSlab", Dimensions=_dims(shape),
                         Type="HyperSlab")
    _xml_ints(slab, [start, [1] * len(start), count])
    _hdf(slab, file_name, dataset)
    return slab


def _xml_zeros(parent, n):
    item = ET.SubElement(parent, "DataItem", Dimensions=str(n), Format="XML",
                         NumberType="Float", Precision="8")
    item.text = " ".join(["0"] * n) if n else ""
    return item


def _document(name):
    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    series = ET.SubElement(domain, "Grid", Name=name, GridType="Collection",
                           CollectionType="Temporal")
    return root, series


def _write(root, path):
    ET.indent(root, space=" ")
    text = '<?xml version="1.0" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    pathlib.Path(path).write_text(text)
    return path


def field_names(fh):
    """The time-stepped grid datasets of an open fields.h5, in file order."""
    return [k for k, d in fh.items()
            if isinstance(d, h5py.Dataset) and d.attrs.get("timestepping", 0)]


def mesh_geometry(lower, upper, nodes, periodic):
    """Dimensions, Origin and DxDyDz of the 3DCoRectMesh, slowest first (z y x)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    nodes, periodic = np.asarray(nodes, np.int64), np.asarray(periodic, bool)
    cells = np.where(periodic, nodes, nodes - 1)
    h = (upper - lower) / cells
    pad = 3 - len(nodes)
    dims = [1] * pad + [int(n) for n in nodes[::-1]]
    origin = [0.0] * pad + list(lower[::-1])
    spacing = [1.0] * pad + list(h[::-1])
    return dims, origin, spacing


def fields_index(fields_path, out_path=None):
    """Write fields.xdmf next to fields.h5 (serial; after the file is closed)."""
    fields_path = pathlib.Path(fields_path)
    out_path = pathlib.Path(out_path or fields_path.with_suffix(".xdmf"))
    root, series = _document("fields")
    with h5py.File(fields_path, "r") as fh:
        times = np.asarray(fh["time"], dtype=float)
        dims, origin, spacing = mesh_geometry(fh.attrs["lower"], fh.attrs["upper"],
                                              fh.attrs["nodes"], fh.attrs["periodic"])
        names = field_names(fh)
        for k, t in enumerate(times):
            grid = ET.SubElement(series, "Grid", Name=f"fields_{k}", GridType="Uniform")
            ET.SubElement(grid, "Time", Value=_num(t))
            ET.SubElement(grid, "Topology", TopologyType="3DCoRectMesh", Dimensions=_dims(dims))
            geometry = ET.SubElement(grid, "Geometry", GeometryType="ORIGIN_DXDYDZ")
            for values in (origin, spacing):
                item = ET.SubElement(geometry, "DataItem", Dimensions="3", Format="XML",
                                     NumberType="Float", Precision="8")
                item.text = _nums(values)
            for name in names:
                d = fh[name]
                attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar",
                                     Center="Node")
                start = [k] + [0] * (d.ndim - 1)
                _hyperslab(attr, fields_path.name, d, start, (1,) + d.shape[1:], dims)
    return _write(root, out_path)


VERTICES = "particles_vertices.h5"


def particles_index(entries, out_path):
    """Write particles.xdmf over particle files [(time, path), ...] (serial), and next to it
    particles_vertices.h5: the Polyvertex connectivity 0 … n−1, shared by all times (ParaView's
    Xdmf3 readers make no cells without one)."""
    out_path = pathlib.Path(out_path)
    root, series = _document("particles")
    counts = []
    for _, path in entries:
        with h5py.File(path, "r") as fh:
            counts.append(fh["mass"].shape[0])
    vertices_path = out_path.parent / VERTICES
    with h5py.File(vertices_path, "w") as vh:
        vertices = vh.create_dataset("vertices", data=np.arange(max(counts), dtype=np.int64))
        for k, (t, path) in enumerate(entries):
            _particle_grid(series, k, t, pathlib.Path(path), out_path, vertices)
    return _write(root, out_path)


def _particle_grid(series, k, t, path, out_path, vertices):
    rel = path.name if path.parent.resolve() == out_path.parent.resolve() else str(path)
    with h5py.File(path, "r") as fh:
        X, V = fh["X"], fh["V"]
        n = X.shape[0]
        dim = int(fh.attrs.get("dim", X.shape[1] if X.ndim == 2 else 1))
        vdim = V.shape[1] if V.ndim == 2 else 1
        grid = ET.SubElement(series, "Grid", Name=f"particles_{k}", GridType="Uniform")
        ET.SubElement(grid, "Time", Value=_num(t))
        topology = ET.SubElement(grid, "Topology", TopologyType="Polyvertex",
                                 NumberOfElements=str(n), NodesPerElement="1")
        if n == vertices.shape[0]:
            _hdf(topology, VERTICES, vertices)
        else:
            _hyperslab(topology, VERTICES, vertices, [0], [n], [n])
        if dim == 1:  # XDMF has no 1D geometry: X along ParaView's X, Y = Z = 0
            geometry = ET.SubElement(grid, "Geometry", GeometryType="X_Y_Z")
            _hdf(geometry, rel, X)
            _xml_zeros(geometry, n)
            _xml_zeros(geometry, n)
        else:
            geometry = ET.SubElement(grid, "Geometry",
                                     GeometryType="XY" if dim == 2 else "XYZ")
            _hdf(geometry, rel, X)
        if vdim == dim > 1:  # the velocity lies in the coordinate space (not 2.5D)
            attr = ET.SubElement(grid, "Attribute", Name="velocity",
                                 AttributeType="Vector", Center="Node")
            _hdf(attr, rel, V)
        for a, name in enumerate(COMPONENT_NAMES[vdim]):
            attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar",
                                 Center="Node")
            if V.ndim == 1:
                _hdf(attr, rel, V)
            else:
                _hyperslab(attr, rel, V, [0, a], [n, 1], [n])
        for name in ("theta", "mass", "gid"):
            if name in fh:
                attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar",
                                     Center="Node")
                _hdf(attr, rel, fh[name])
