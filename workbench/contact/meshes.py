"""Deterministic meshes of the zSurface tissue: a tetrahedral slab (.vtk) and a visual (.obj).

Drake's compliant hydroelastic `Mesh` must be a tetrahedral .vtk with interior vertices (a
compliant .obj silently becomes its convex hull, which for a height field is a box). The slab
lies under the surface: its top is z(x, y), its bottom z(x, y) − thickness, and it has one
middle vertex layer at half the thickness. Drake's pressure field for a volume mesh is
E·d/d_max, with d the vertex distance to the mesh boundary, so the pressure rises linearly
from 0 at the top to E at the middle layer (gradient ≈ 2E/thickness) and falls to 0 again at
the bottom.

Files are written once into a cache directory keyed by every parameter that shapes them.
"""

import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from workbench.contact.surfaces import ZSurface

# Kuhn (Freudenthal) split of a hexahedral cell into 6 tetrahedra along the 000–111
# diagonal: the same split in every cell makes the faces of neighbouring cells conform.
_KUHN_PATHS = ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0))


def cache_directory(name: str = "meshes") -> Path:
    """The workbench's cache folder `name` (made if missing): generated meshes in "meshes",
    finished sweep cases in "cases" (`workbench.sweeps.cache`); under $WORKBENCH_CACHE, else
    ~/.cache/workbench, else a temp dir."""
    for candidate in (
        os.environ.get("WORKBENCH_CACHE"),
        os.path.join(os.path.expanduser("~"), ".cache", "workbench"),
        os.path.join(tempfile.gettempdir(), "workbench-cache"),
    ):
        if not candidate:
            continue
        path = Path(candidate) / name
        try:
            path.mkdir(parents=True, exist_ok=True)
            return path
        except OSError:
            continue
    raise OSError(f"no writable cache directory for {name!r}")


def _cells(surface: ZSurface, spacing: float) -> tuple[int, int]:
    """Grid cells of the slab in x and y at `spacing` [m] (at least one each)."""
    nx = max(1, math.ceil((surface.x_max - surface.x_min) / spacing - 1e-9))
    ny = max(1, math.ceil((surface.y_max - surface.y_min) / spacing - 1e-9))
    return nx, ny


def slab_tetrahedron_count(surface: ZSurface, spacing: float) -> int:
    """Tetrahedra of the slab `slab_vertices_and_tetrahedra` makes, without making it: 6 per
    hexahedral cell, two vertex layers of cells."""
    nx, ny = _cells(surface, spacing)
    return 12 * nx * ny


# Drake refines its sphere meshes at most this often (make_sphere_mesh.h); any finer hint
# gives the level-8 mesh.
_DRAKE_MAX_SPHERE_LEVEL = 8


def sphere_mesh_element_count(radius: float, resolution_hint: float) -> int:
    """Tetrahedra of Drake's compliant hydroelastic sphere mesh, or triangles of its rigid one
    (both 8·4ᴸ): the refinement level L of drake/geometry/proximity/make_sphere_mesh.h, whose
    equator chords are at most `resolution_hint` [m] long."""
    edge = min(resolution_hint, 2.0 * radius)
    level = max(0, math.ceil(math.log2(math.pi / math.asin(edge / (2.0 * radius)))) - 2)
    return 8 * 4 ** min(level, _DRAKE_MAX_SPHERE_LEVEL)


#: A rectangle (x_lo, x_hi, y_lo, y_hi) [m] of the zSurface domain.
Region = tuple[float, float, float, float]


def _grid(
    surface: ZSurface, spacing: float, region: Region | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The grid lines in x and y: the whole domain's, or those of its cells that meet
    `region` (the same coordinates, so a cropped slab is a piece of the whole one)."""
    nx, ny = _cells(surface, spacing)
    xs = np.linspace(surface.x_min, surface.x_max, nx + 1)
    ys = np.linspace(surface.y_min, surface.y_max, ny + 1)
    if region is None:
        return xs, ys
    x_lo, x_hi, y_lo, y_hi = region
    return _lines_over(xs, x_lo, x_hi), _lines_over(ys, y_lo, y_hi)


def _lines_over(lines: np.ndarray, low: float, high: float) -> np.ndarray:
    """The grid lines of the cells that meet [low, high]: at least two cells (a slab one
    cell wide has no interior vertex), all the domain's if it has fewer."""
    first = max(0, int(np.searchsorted(lines, low, side="right")) - 1)
    last = min(len(lines) - 1, int(np.searchsorted(lines, high, side="left")))
    last = min(len(lines) - 1, max(last, first + 2))
    first = max(0, min(first, last - 2))
    return lines[first : last + 1]


def slab_vertices_and_tetrahedra(
    surface: ZSurface,
    thickness: float,
    spacing: float,
    top_offset: float = 0.0,
    region: Region | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) [m] and positively oriented tetrahedra (M, 4) of the slab.

    The slab's top is the surface lowered by `top_offset` [m] (a bone slab starts at the
    tissue thickness), its bottom `thickness` [m] lower still, both measured along −z. With
    a `region`, only the cells of the domain's grid that meet it (`slab_region`).
    """
    xs, ys = _grid(surface, spacing, region)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z_top = surface.height(X, Y) - top_offset
    layers = [Z_top, Z_top - 0.5 * thickness, Z_top - thickness]
    nx, ny, nk = len(xs), len(ys), len(layers)
    vertices = np.stack(
        [
            np.broadcast_to(X[..., None], (nx, ny, nk)),
            np.broadcast_to(Y[..., None], (nx, ny, nk)),
            np.stack(layers, axis=-1),
        ],
        axis=-1,
    ).reshape(-1, 3)

    def index(i, j, k):
        return (i * ny + j) * nk + k

    i, j, k = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nk - 1), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    tets = []
    for path in _KUHN_PATHS:
        corner = np.zeros(3, dtype=int)
        chain = [index(i, j, k)]
        for axis in path:
            corner[axis] = 1
            chain.append(index(i + corner[0], j + corner[1], k + corner[2]))
        tets.append(np.stack(chain, axis=-1))
    tets = np.concatenate(tets, axis=0)
    # Drake wants ((v1−v0)×(v2−v0))·(v3−v0) > 0; swap two vertices where it is not.
    v = vertices[tets]
    volume6 = np.einsum(
        "ij,ij->i", np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), v[:, 3] - v[:, 0]
    )
    flip = volume6 < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    return vertices, tets


def boundary_vertex_mask(num_vertices: int, tetrahedra: np.ndarray) -> np.ndarray:
    """True for vertices on a boundary face (a triangle used by exactly one tetrahedron)."""
    faces = np.concatenate(
        [
            tetrahedra[:, [0, 1, 2]],
            tetrahedra[:, [0, 1, 3]],
            tetrahedra[:, [0, 2, 3]],
            tetrahedra[:, [1, 2, 3]],
        ]
    )
    faces = np.sort(faces, axis=1)
    unique, counts = np.unique(faces, axis=0, return_counts=True)
    mask = np.zeros(num_vertices, dtype=bool)
    mask[unique[counts == 1].ravel()] = True
    return mask


def _key(*parts) -> str:
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:16]


def zsurface_slab_vtk(
    surface: ZSurface,
    thickness: float,
    spacing: float,
    top_offset: float = 0.0,
    region: Region | None = None,
) -> Path:
    """Path of the cached tetrahedral slab .vtk (legacy ASCII unstructured grid): the whole
    domain's, or the cells meeting `region`."""
    xs, ys = _grid(surface, spacing, region)
    cells = None if region is None else (xs[0], xs[-1], ys[0], ys[-1])
    path = cache_directory() / (
        f"zsurface_slab_{_key(surface, thickness, spacing, top_offset, 'v1', *(cells or ()))}.vtk"
    )
    if path.exists():
        return path
    vertices, tets = slab_vertices_and_tetrahedra(surface, thickness, spacing, top_offset, region)
    lines = [
        "# vtk DataFile Version 3.0",
        "workbench zSurface slab",
        "ASCII",
        "DATASET UNSTRUCTURED_GRID",
        f"POINTS {len(vertices)} double",
    ]
    lines += [f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines.append(f"CELLS {len(tets)} {5 * len(tets)}")
    lines += [f"4 {a} {b} {c} {d}" for a, b, c, d in tets]
    lines.append(f"CELL_TYPES {len(tets)}")
    lines += ["10"] * len(tets)
    _write_atomically(path, "\n".join(lines) + "\n")
    return path


def zsurface_visual_obj(surface: ZSurface, spacing: float) -> Path:
    """Path of the cached .obj of the surface itself (top face only), for illustration."""
    path = cache_directory() / f"zsurface_top_{_key(surface, spacing, 'v1')}.obj"
    if path.exists():
        return path
    xs, ys = _grid(surface, spacing)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = surface.height(X, Y)
    ny = len(ys)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in zip(X.ravel(), Y.ravel(), Z.ravel())]
    for i in range(len(xs) - 1):
        for j in range(ny - 1):
            a, b, c, d = i * ny + j + 1, (i + 1) * ny + j + 1, (i + 1) * ny + j + 2, i * ny + j + 2
            lines += [f"f {a} {b} {c}", f"f {a} {c} {d}"]  # counter-clockwise seen from +z
    _write_atomically(path, "\n".join(lines) + "\n")
    return path


def slab_region(surface: ZSurface, points_xy: np.ndarray, margin: float) -> Region:
    """The rectangle the slab must cover for a tool that visits `points_xy` (K, 2) [m], and
    for the contact calibration at `surface.reference_contact()`: their bounding box grown
    by `margin` [m] on every side, within the domain.

    Why a piece is enough, and gives the same pressure: Drake's pressure at a vertex is
    E·φ/H (make_mesh_field.h), φ its distance to the mesh boundary and H the largest φ. A
    vertex farther than φ from the piece's cut faces has the same φ as in the whole slab,
    so with `margin` larger than the tool's reach plus the slab thickness every vertex the
    tool meets does. H may differ; the calibration, made on the same piece, scales E with
    it, so E/H, hence every pressure the tool meets, is the whole slab's.
    """
    points = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    centre, _ = surface.reference_contact()
    points = np.vstack([points, centre[None, :2]])
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    return (
        max(surface.x_min, float(low[0])),
        min(surface.x_max, float(high[0])),
        max(surface.y_min, float(low[1])),
        min(surface.y_max, float(high[1])),
    )


def snap_region(surface: ZSurface, spacing: float, region: Region) -> Region:
    """`region` grown to the lines of the grid cells it meets (what `slab_vertices_and_
    tetrahedra` meshes): regions that mesh the same piece are then the same key."""
    xs, ys = _grid(surface, spacing, region)
    return float(xs[0]), float(xs[-1]), float(ys[0]), float(ys[-1])


def _write_atomically(path: Path, text: str) -> None:
    # Parallel test workers may race to write the same file; rename is atomic.
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=path.suffix)
    with os.fdopen(handle, "w") as f:
        f.write(text)
    os.replace(temporary, path)
