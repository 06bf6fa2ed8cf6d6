"""Off-screen renders of a run's grid fields:  python -m hpm_petsc.render OUTPUT_DIR

- 2D runs: the slice (x across, z up) coloured by θ′ with velocity arrows, per saved time
- 3D runs: isosurfaces θ′ = ±½ max|θ′| (red warm, blue cold) in the domain outline, with
  velocity arrows on the horizontal cut at mid-height, per saved time

One PNG per time of fields.h5, render_t<time>.png next to the run's other figures (labels in
ASCII: VTK's bundled font has no Greek letters).  Needs the `viz` extra (pyvista, vtk); no
display is needed: pyvista renders off-screen (VTK's EGL window when libEGL is there).
"""
import ctypes.util
import os
import pathlib
import sys

import numpy as np

WINDOW = (1200, 900)


def _pyvista():
    if not os.environ.get("DISPLAY"):
        # VTK would try X first and warn "bad X server connection" before falling back
        if ctypes.util.find_library("EGL"):
            os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv
    pv.OFF_SCREEN = True
    return pv


def _mesh(pv, f, k):
    """The grid fields at saved time k as pyvista ImageData (x, (y,) z → X, Y, Z)."""
    nodes = [int(n) for n in f["nodes"]]
    lower, upper = np.asarray(f["lower"], float), np.asarray(f["upper"], float)
    periodic = np.asarray(f["periodic"], bool)
    cells = np.where(periodic, nodes, np.asarray(nodes) - 1)
    h = (upper - lower) / cells
    pad = 3 - len(nodes)
    mesh = pv.ImageData(dimensions=nodes + [1] * pad, origin=list(lower) + [0.0] * pad,
                        spacing=list(h) + [1.0] * pad)
    names = [c for c in ("u", "v", "w") if c in f]
    for name in names + ["theta", "theta_prime", "density"]:
        if name in f:
            mesh.point_data[name] = np.ravel(f[name][k])  # (z, y, x) C order = VTK's order
    if len(nodes) == 2:   # the slice's plane velocity (u, w) along (X, Y)
        vel = [f["u"][k].ravel(), f["w"][k].ravel(), np.zeros(mesh.n_points)]
    else:
        vel = [f[c][k].ravel() for c in ("u", "v", "w")]
    mesh.point_data["velocity"] = np.column_stack(vel)
    return mesh, h


def _glyphs(points, h_min, stride_cells):
    """Arrows for the velocity of a point set, the longest about stride_cells cells long."""
    speed = np.linalg.norm(points.point_data["velocity"], axis=1)
    vmax = float(speed.max()) if speed.size else 0.0
    if not vmax > 0:
        return None
    points.point_data["speed"] = speed
    return points.glyph(orient="velocity", scale="speed",
                        factor=stride_cells * h_min / vmax, tolerance=None)


def _top(th):
    """max |θ′| over the finite values (0 if there are none: a blown-up run)."""
    finite = np.isfinite(th)
    return float(np.abs(th[finite]).max()) if finite.any() else 0.0


def _symmetric_range(th):
    """Colour range ±vmax of θ′ ignoring the wall rows (as plot.py)."""
    inner = th[2:-2] if th.shape[0] > 8 else th
    inner = np.abs(inner[np.isfinite(inner)])
    return (float(np.percentile(inner, 99.5)) if inner.size else 0.0) or _top(th) or 1.0


def render_2d(pv, f, k, path):
    mesh, h = _mesh(pv, f, k)
    nx, nz = (int(n) for n in f["nodes"])
    th = np.asarray(f["theta_prime"][k])
    vmax = _symmetric_range(th)
    stride = max(nx // 24, 1)
    p = pv.Plotter(off_screen=True, window_size=WINDOW)
    p.set_background("white")
    p.add_mesh(mesh, scalars="theta_prime", cmap="RdBu_r", clim=(-vmax, vmax), lighting=False,
               scalar_bar_args=dict(title="theta'", color="black", vertical=True))
    sub = mesh.extract_subset((0, nx - 1, 0, nz - 1, 0, 0), rate=(stride, stride, 1))
    arrows = _glyphs(sub, float(h.min()), 0.9 * stride)
    if arrows is not None:
        p.add_mesh(arrows, color="black")
    t = float(f["time"][k])
    p.add_text(f"theta' and velocity, t = {t:g}", color="black", font_size=14)
    p.view_xy()
    p.camera.zoom(1.15)
    p.screenshot(str(path))
    p.close()
    return path


def render_3d(pv, f, k, path):
    mesh, h = _mesh(pv, f, k)
    nx, ny, nz = (int(n) for n in f["nodes"])
    th = np.asarray(f["theta_prime"][k])
    top = _top(th)
    p = pv.Plotter(off_screen=True, window_size=WINDOW)
    p.set_background("white")
    p.add_mesh(mesh.outline(), color="black")
    if top > 0:
        for level, colour in ((0.5 * top, "firebrick"), (-0.5 * top, "royalblue")):
            surface = mesh.contour([level], scalars="theta_prime")
            if surface.n_points:
                p.add_mesh(surface, color=colour, opacity=0.75, smooth_shading=True)
    iz = nz // 2
    cut = mesh.extract_subset((0, nx - 1, 0, ny - 1, iz, iz))
    p.add_mesh(cut, scalars="theta_prime", cmap="RdBu_r", clim=(-top or -1.0, top or 1.0),
               opacity=0.35, show_scalar_bar=True,
               scalar_bar_args=dict(title="theta'", color="black", vertical=True))
    stride = max(nx // 16, 1)
    sub = mesh.extract_subset((0, nx - 1, 0, ny - 1, iz, iz), rate=(stride, stride, 1))
    arrows = _glyphs(sub, float(h.min()), 0.9 * stride)
    if arrows is not None:
        p.add_mesh(arrows, color="black")
    t = float(f["time"][k])
    z = float(f["lower"][2]) + iz * float(h[2])
    p.add_text(f"theta' = ±{0.5 * top:.3g}, velocity at z = {z:.3g}, t = {t:g}",
               color="black", font_size=14)
    p.view_isometric()
    p.screenshot(str(path))
    p.close()
    return path


def render(outdir):
    """Renders of every saved time; returns the PNG paths."""
    from .io.fields import read_fields
    outdir = pathlib.Path(outdir)
    f = read_fields(outdir / "fields.h5")
    dim = len(f["nodes"])
    if dim not in (2, 3):
        raise ValueError(f"{outdir}: a {dim}D run; renders are for 2D and 3D runs")
    pv = _pyvista()
    draw = render_2d if dim == 2 else render_3d
    return [draw(pv, f, k, outdir / f"render_t{float(t):g}.png")
            for k, t in enumerate(f["time"])]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    usage = ("usage: python -m hpm_petsc.render OUTPUT_DIR (a 2D or 3D run's output directory "
             "with fields.h5)")
    if len(argv) != 1 or argv[0].startswith("-"):
        sys.stderr.write(usage + "\n")
        return 2
    outdir = pathlib.Path(argv[0])
    fields = outdir / "fields.h5"
    if not fields.is_file():
        sys.stderr.write(f"hpm_petsc.render: {fields}: no such file (a run's output directory "
                         "with output.field_times set)\n")
        return 2
    try:
        import h5py
        with h5py.File(fields, "r") as fh:
            dim, n_times = len(fh.attrs["nodes"]), fh["time"].shape[0]
    except Exception as exc:
        sys.stderr.write(f"hpm_petsc.render: {fields}: not a finished run's fields file "
                         f"({exc.__class__.__name__})\n")
        return 2
    if dim not in (2, 3) or n_times == 0:
        what = f"a {dim}D run" if dim not in (2, 3) else "no saved times"
        sys.stderr.write(f"hpm_petsc.render: {fields}: {what}; renders are for 2D and 3D "
                         "runs with field output\n")
        return 2
    try:
        _pyvista()
    except ImportError:
        sys.stderr.write("hpm_petsc.render: pyvista is not installed (pip install -e '.[viz]' "
                         "-c constraints.txt)\n")
        return 2
    for p in render(outdir):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
