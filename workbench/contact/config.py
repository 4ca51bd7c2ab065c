"""Contact settings of chapter 1: the tissue law (9)–(10) and how Drake realises it.

`ContactConfig` is a field of the typed YAML scenario (loaded with
`pydrake.common.yaml.yaml_load_typed`), so it holds plain types only.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

from workbench.contact.meshes import slab_tetrahedron_count, sphere_mesh_element_count
from workbench.contact.surfaces import SphereSurface, Surface
from workbench.errors import WorkbenchInputError, bad_value
from workbench.fields import check_fields, quantity

#: The two interaction models; see `workbench.contact.tissue` for what each one means in Drake.
CONTACT_MODELS = ("hydroelastic", "kelvin_voigt")

#: Radius of the massage tool's sphere [m] (docs/dissertation.md, "Tool and work surfaces").
TOOL_SPHERE_RADIUS = 0.03

MAX_MESH_ELEMENTS = 150_000
"""The most tetrahedra of a tissue or bone mesh, or triangles of the tool's, that a hint or
spacing may ask for. Room for the finest meshes measured (benchmarks/bench_contact_resolution.py:
the sphere at hint 0.0025 m, 131,072 tetrahedra, 3 s to build) and the default zSurface slab
(134,400, 11 s; a Diagram meshes only the piece under its path, `AddTissue(near=…)`, some
10,000 under the default section); the next refinement (≈ 525,000) takes 15–75 s to build
before the first step, and every step's contact cost grows with it."""


@dataclass
class ContactConfig:
    """Tool–tissue contact: the dissertation's law (9)–(10) and its Drake realisation.

    The law is N = −(c·Δz + k·Δż)·ν and a regularised Coulomb friction F = −f·N·v/|v|
    (dissertation eq. 9–10, c = 10000 N/m, k = 100 N·s/m, f = 0.25).
    """

    # "hydroelastic" (default): compliant tissue, rigid tool, modulus calibrated so the static
    # normal force at `operating_depth` is c·Δz; the force grows ≈ quadratically with depth.
    # "kelvin_voigt": Drake point contact under SAP, exactly N = c·Δz + k·Δż (law 9).
    model: str = "hydroelastic"

    # c of eq. (9): normal stiffness of the tissue [N/m]. From a jelly (1 N/m) to stiffer than
    # any tissue (bone is bone_stiffness_factor times this).
    stiffness: float = quantity(10000.0, "N/m", at_least=1.0, at_most=1e8, noun="stiffness")

    # k of eq. (9): normal damping of the tissue [N·s/m].
    damping: float = quantity(100.0, "N·s/m", at_least=0.0, at_most=1e5, noun="damping")

    # f of eq. (10): Coulomb friction coefficient between tool and tissue [-].
    friction: float = quantity(0.25, at_least=0.0, at_most=10.0, noun="coefficient")

    # Depth at which the hydroelastic model is calibrated to c·Δz and k [m]
    # (2 mm: the immersion of experiment 1.2.5). At most the tool's radius: deeper, the tool
    # sphere is under the surface whole.
    operating_depth: float = quantity(
        0.002, "m", at_least=1e-4, at_most=TOOL_SPHERE_RADIUS, noun="depth"
    )

    # Soft-tissue thickness over rigid bone [m]; None = tissue of unbounded thickness
    # (the two interaction models of §1.2.4). Under the sphere's 0.12 m radius.
    tissue_thickness: float | None = quantity(
        None, "m", at_least=1e-4, at_most=0.1, noun="thickness"
    )

    # How much stiffer bone is than tissue [-]: bone point stiffness (Kelvin–Voigt) or bone
    # pressure gradient (hydroelastic) = factor × the tissue's.
    bone_stiffness_factor: float = quantity(100.0, above=1.0, at_most=1e4, noun="factor")

    # Resolution hint of the compliant tissue sphere's tetrahedral mesh [m]; hydroelastic only.
    # benchmarks/bench_contact_resolution.py: the coarsest hint whose force at the operating
    # depth is within 2 % of the finest mesh's (0.005: −0.9 %; 0.01: −4.4 %; 740 polygons).
    # Any hint of the sphere's diameter or more gives Drake's coarsest mesh (an octahedron).
    # A step's contact cost is per polygon (≈ 2.7 µs of geometry, as much again in SAP), not
    # per tetrahedron: a shell of compact tetrahedra under the tool, at the same surface
    # resolution, made as many polygons at the same cost as Drake's sphere of slivers.
    # Under force control the tool stays near the calibration depth and 0.01 suffices
    # (benchmarks/bench_hydro_force.py, scenario puma-sphere-force-live).
    tissue_resolution_hint: float = quantity(0.005, "m", at_least=1e-4, at_most=0.25, noun="length")

    # Resolution hint of the rigid tool sphere's surface mesh [m]; hydroelastic only. The
    # calibration absorbs the mesh's effect at the operating depth; elsewhere a coarse tool
    # bends the force–depth curve: calibrated at 2 mm, the force at 1/3/4/5 mm is within 4 %
    # of a 0.002 mesh's at 0.005, but 12–20 % off at 0.0075 or 0.01. A finer tool costs
    # more contact polygons (≈ 4 µs each per step).
    tool_resolution_hint: float = quantity(
        0.005, "m", at_least=1e-4, at_most=2 * TOOL_SPHERE_RADIUS, noun="length"
    )

    # Grid spacing of the zSurface tissue slab mesh in x and y [m]; hydroelastic only. At most
    # 0.1 m: coarser, the grid has under five points per period of the relief (π/7 m in y).
    slab_spacing: float = quantity(0.01, "m", at_least=1e-3, at_most=0.1, noun="spacing")

    # Slab thickness of the zSurface tissue when tissue_thickness is None [m].
    default_slab_thickness: float = quantity(
        0.04, "m", at_least=1e-3, at_most=0.5, noun="thickness"
    )

    def validate(self, surface: Surface | None = None) -> None:
        """Raises WorkbenchInputError naming the first bad field, its value and what is allowed.

        With `surface`, also checks that the meshes the hydroelastic model builds on it stay
        under `MAX_MESH_ELEMENTS` (the tool's is checked always).
        """
        check_fields(self, "contact.")
        if self.model not in CONTACT_MODELS:
            raise bad_value(
                "contact.model", self.model, f"must be one of {', '.join(CONTACT_MODELS)}"
            )
        if self.model != "hydroelastic":
            return  # point contact builds no mesh
        _check_mesh(
            "contact.tool_resolution_hint",
            self.tool_resolution_hint,
            lambda h: sphere_mesh_element_count(TOOL_SPHERE_RADIUS, h),
            f"triangles on the r = {TOOL_SPHERE_RADIUS} m tool sphere",
        )
        if isinstance(surface, SphereSurface):
            radii = [surface.radius]
            if self.tissue_thickness is not None and self.tissue_thickness < surface.radius:
                radii.append(surface.radius - self.tissue_thickness)  # bone shares the hint
            _check_mesh(
                "contact.tissue_resolution_hint",
                self.tissue_resolution_hint,
                lambda h: max(sphere_mesh_element_count(r, h) for r in radii),
                f"tetrahedra in the R = {surface.radius:g} m sphere",
            )
        elif surface is not None:
            width, depth = surface.x_max - surface.x_min, surface.y_max - surface.y_min
            _check_mesh(
                "contact.slab_spacing",
                self.slab_spacing,
                lambda s: slab_tetrahedron_count(surface, s),
                f"tetrahedra in the {width:g} m × {depth:g} m zSurface slab",
            )


def _check_mesh(key: str, value: float, count: Callable[[float], int], what: str) -> None:
    """Raises naming `key` when the mesh at `value` (a hint or spacing [m]; the mesh coarsens
    as it grows) has more than MAX_MESH_ELEMENTS elements, and says from where it has not."""
    elements = count(value)
    if elements <= MAX_MESH_ELEMENTS:
        return
    low, high = value, value
    while count(high) > MAX_MESH_ELEMENTS:
        low, high = high, 2.0 * high
    for _ in range(60):  # the count steps down as the value grows: bisect for its step
        middle = 0.5 * (low + high)
        low, high = (middle, high) if count(middle) > MAX_MESH_ELEMENTS else (low, middle)
    scale = 10.0 ** (math.floor(math.log10(high)) - 2)
    smallest = math.ceil(high / scale) * scale  # three significant digits, rounded up
    raise bad_value(
        key,
        value,
        f"a value whose mesh has at most {MAX_MESH_ELEMENTS:,} {what} (this one: "
        f"{elements:,}); ≥ {smallest:.3g} m",
    )


__all__ = [
    "CONTACT_MODELS",
    "MAX_MESH_ELEMENTS",
    "TOOL_SPHERE_RADIUS",
    "ContactConfig",
    "WorkbenchInputError",
]
