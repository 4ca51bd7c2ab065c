"""Contact settings of chapter 1: the tissue law (9)–(10) and how Drake realises it.

`ContactConfig` is a field of the typed YAML scenario (loaded with
`pydrake.common.yaml.yaml_load_typed`), so it holds plain types only.
"""

from dataclasses import dataclass

from workbench.errors import WorkbenchInputError, bad_value
from workbench.fields import check_fields, quantity

#: The two interaction models; see `workbench.contact.tissue` for what each one means in Drake.
CONTACT_MODELS = ("hydroelastic", "kelvin_voigt")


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

    # c of eq. (9): normal stiffness of the tissue [N/m].
    stiffness: float = quantity(10000.0, "N/m", above=0.0, noun="stiffness")

    # k of eq. (9): normal damping of the tissue [N·s/m].
    damping: float = quantity(100.0, "N·s/m", at_least=0.0, noun="damping")

    # f of eq. (10): Coulomb friction coefficient between tool and tissue [-].
    friction: float = quantity(0.25, at_least=0.0, noun="coefficient")

    # Depth at which the hydroelastic model is calibrated to c·Δz and k [m]
    # (2 mm: the immersion of experiment 1.2.5).
    operating_depth: float = quantity(0.002, "m", above=0.0, noun="depth")

    # Soft-tissue thickness over rigid bone [m]; None = tissue of unbounded thickness
    # (the two interaction models of §1.2.4).
    tissue_thickness: float | None = quantity(None, "m", above=0.0, noun="thickness")

    # How much stiffer bone is than tissue [-]: bone point stiffness (Kelvin–Voigt) or bone
    # pressure gradient (hydroelastic) = factor × the tissue's.
    bone_stiffness_factor: float = quantity(100.0, above=1.0, noun="factor")

    # Resolution hint of the compliant tissue sphere's tetrahedral mesh [m]; hydroelastic only.
    # benchmarks/bench_contact_resolution.py: the coarsest hint whose force at the operating
    # depth is within 2 % of the finest mesh's (0.005: −0.9 %; 0.01: −4.4 %; 740 polygons).
    tissue_resolution_hint: float = quantity(0.005, "m", above=0.0, noun="length")

    # Resolution hint of the rigid tool sphere's surface mesh [m]; hydroelastic only. The
    # calibration absorbs the mesh's effect at the operating depth; elsewhere a coarse tool
    # bends the force–depth curve: calibrated at 2 mm, the force at 1/3/4/5 mm is within 4 %
    # of a 0.002 mesh's at 0.005, but 12–20 % off at 0.0075 or 0.01. A finer tool costs
    # more contact polygons (≈ 4 µs each per step).
    tool_resolution_hint: float = quantity(0.005, "m", above=0.0, noun="length")

    # Grid spacing of the zSurface tissue slab mesh in x and y [m]; hydroelastic only.
    slab_spacing: float = quantity(0.01, "m", above=0.0, noun="spacing")

    # Slab thickness of the zSurface tissue when tissue_thickness is None [m].
    default_slab_thickness: float = quantity(0.04, "m", above=0.0, noun="thickness")

    def validate(self) -> None:
        """Raises WorkbenchInputError naming the first bad field, its value and what is allowed."""
        check_fields(self, "contact.")
        if self.model not in CONTACT_MODELS:
            raise bad_value(
                "contact.model", self.model, f"must be one of {', '.join(CONTACT_MODELS)}"
            )


__all__ = ["CONTACT_MODELS", "ContactConfig", "WorkbenchInputError"]
