"""Study `puma-tissue`: static normal force vs depth of the massage tool in the tissue.

Chapter 1, "Tool and work surfaces" (docs/dissertation.md) (tissue of unbounded thickness, or over bone) and
"Contact law (9)–(10)" (N = c·Δz). For the r = 30 mm tool sphere pressed along the normal at
the top of the sphere (R = 0.12 m), friction off, with `static_normal_force` (the plant's own
SAP contact results):

* Kelvin–Voigt point contact, unbounded and over bone (thickness t): law (9) itself;
* hydroelastic, unbounded and over bone, modulus calibrated by
  `calibrate_hydroelastic_modulus` to c·δ₀ at the operating depth δ₀: ≈ quadratic;
* hydroelastic with a finer tool mesh (how much of the gap to the closed form is the mesh);
* hydroelastic on the zSurface at its domain centre (0, 0.5) m: a ±0.1 m patch of the same
  height field with the default 10 mm slab spacing. Its forces equal the full domain's (4 mm:
  78.5805 N both; E differs by 0.4 % because Drake scales a mesh's pressure by its largest
  interior distance) at a thirtieth of the cost;
* the calibrated modulus E vs the chosen operating depth δ₀ (E ∝ 1/δ₀ for a quadratic law).

Beside each curve its closed form (`workbench.tissue_metrics`): c·δ (+ β·c·(δ − t)), the exact
sphere-in-sphere integral, its paraboloid limit π·r_eff·E/R·δ². Writes force_depth.csv,
modulus_vs_operating_depth.csv, force_depth.png, modulus_calibration.png, sweep/ (one case
per curve) and summary.json. Backs no numbered claim.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from workbench.claims import ClaimResult
from workbench.contact.calibration import (
    TOOL_SPHERE_RADIUS,
    calibrate_hydroelastic_moduli,
    contact_parameters,
    static_normal_force,
    static_normal_forces,
)
from workbench.contact.config import ContactConfig
from workbench.contact.surfaces import SphereSurface, ZSurface
from workbench.errors import bad_value
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "puma-tissue"
DESCRIPTION = "1.2.4: tool force vs depth, tissue and tissue over bone, both contact models"

SPHERE = SphereSurface()
_Z = ZSurface()
#: The zSurface around its domain centre (the calibration point), ±0.1 m: same height field.
Z_PATCH = dataclasses.replace(
    _Z,
    x_min=0.5 * (_Z.x_min + _Z.x_max) - 0.1,
    x_max=0.5 * (_Z.x_min + _Z.x_max) + 0.1,
    y_min=0.5 * (_Z.y_min + _Z.y_max) - 0.1,
    y_max=0.5 * (_Z.y_min + _Z.y_max) + 0.1,
)
SURFACES = {"sphere": SPHERE, "zsurface": Z_PATCH}

#: Tissue thickness over bone [m] of the bone cases (the sweep reaches 2.4× past it).
THICKNESS = 0.005
DEPTH_MAX = 0.012
#: Depths as fractions of depth_max: 0.5 mm steps, or (quick) 0, 2, 4, 8, 12 mm — both hold
#: δ₀ = 2 mm and at least two samples past t = 5 mm for the slope there.
DEPTH_FRACTIONS = {False: np.linspace(0.0, 1.0, 25), True: np.array([0.0, 1, 2, 4, 6]) / 6.0}
OPERATING_DEPTHS = {False: np.linspace(0.0005, 0.006, 12), True: np.array([0.001, 0.002, 0.004])}
#: Tool mesh of the mesh-effect reference curve [m] (default 5 mm).
FINE_TOOL_HINT = 0.002

# The contact fields a user may override (model and tissue_thickness are set per case).
_OVERRIDABLE = tuple(
    f.name for f in dataclasses.fields(ContactConfig) if f.name not in ("model", "friction")
)


def _cases(quick: bool, thickness: float) -> list[tuple[str, dict]]:
    """(case id, per-case params), slowest first so two workers finish together."""
    hydro, kv = "hydroelastic", "kelvin_voigt"
    cases = [
        ("sphere_hydroelastic_bone", "force", "sphere", hydro, thickness, None),
        ("sphere_hydroelastic", "force", "sphere", hydro, None, None),
        ("modulus_vs_operating_depth", "modulus", "sphere", hydro, None, None),
        ("sphere_hydroelastic_fine_tool", "force", "sphere", hydro, None, FINE_TOOL_HINT),
        ("zsurface_hydroelastic", "force", "zsurface", hydro, None, None),
        ("sphere_kelvin_voigt_bone", "force", "sphere", kv, thickness, None),
        ("sphere_kelvin_voigt", "force", "sphere", kv, None, None),
    ]
    if quick:  # the fine-tool curve only explains a gap; the full run shows it
        cases = [c for c in cases if c[0] != "sphere_hydroelastic_fine_tool"]
    return [
        (
            case,
            {
                "kind": kind,
                "surface": surface,
                "contact.model": model,
                "contact.tissue_thickness": t,
                "tool_hint": hint,
            },
        )
        for case, kind, surface, model, t, hint in cases
    ]


def curve_case(params: dict) -> CaseResult:
    """One curve (sweep case function): forces over `depths`, or E over operating depths."""
    fields = {k.removeprefix("contact."): v for k, v in params.items() if k.startswith("contact.")}
    config = ContactConfig(**fields)
    if params["tool_hint"] is not None:
        config = dataclasses.replace(config, tool_resolution_hint=params["tool_hint"])
    config.validate()
    surface = SURFACES[params["surface"]]
    depths = np.asarray(params["depths"], dtype=float)
    if params["kind"] == "modulus":
        operating = np.asarray(params["operating_depths"], dtype=float)
        moduli = calibrate_hydroelastic_moduli(
            surface, TOOL_SPHERE_RADIUS, operating, config.stiffness, config
        )
        return CaseResult(
            {"points": len(operating)}, {"operating_depth_m": operating, "modulus_Pa": moduli}
        )
    forces = static_normal_forces(surface, config, depths)
    d0 = config.operating_depth
    hit = np.flatnonzero(np.isclose(depths, d0, rtol=0.0, atol=1e-12))
    at_d0 = forces[hit[0]] if hit.size else static_normal_force(surface, config, d0)
    parameters = contact_parameters(surface, config)
    return CaseResult(
        {
            "modulus_Pa": parameters.modulus,
            "relaxation_time_s": float(parameters.relaxation_time),
            "force_at_operating_depth_N": float(at_d0),
        },
        {"depth_m": depths, "force_N": forces},
    )


def _base_config(overrides: dict | None) -> tuple[ContactConfig, float, float]:
    """The base ContactConfig, bone thickness and sweep depth from `contact.<field>` and
    `depth_max` overrides."""
    fields, thickness, depth_max = {}, THICKNESS, DEPTH_MAX
    for key, value in (overrides or {}).items():
        name = key.removeprefix("contact.")
        if key == "depth_max":
            depth_max = value
        elif key == "contact.tissue_thickness":
            thickness = value
        elif key.startswith("contact.") and name in _OVERRIDABLE:
            fields[name] = value
        else:
            allowed = ", ".join(
                ["depth_max", "contact.tissue_thickness"]
                + [f"contact.{n}" for n in _OVERRIDABLE if n != "tissue_thickness"]
            )
            raise bad_value("override", key, f"one of {allowed}")
    config = ContactConfig(**fields)
    config.validate()
    if not isinstance(depth_max, (int, float)) or not 0.0 < depth_max < TOOL_SPHERE_RADIUS:
        raise bad_value("depth_max", depth_max, f"a depth in (0, {TOOL_SPHERE_RADIUS}) m")
    if not isinstance(thickness, (int, float)) or not 0.0 < thickness < depth_max:
        raise bad_value(
            "contact.tissue_thickness",
            thickness,
            f"a thickness in (0, depth_max = {depth_max}) m, so bone is reached",
        )
    return config, float(thickness), float(depth_max)


def run(
    out_dir: Path,
    *,
    quick: bool = False,
    overrides: dict | None = None,
    progress=None,
    executor: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
) -> dict:
    """Runs every curve and writes the study folder `out_dir` whole (or not at all)."""
    from workbench.studies.puma_tissue_metrics import closed_forms, tissue_metrics
    from workbench.studies.puma_tissue_plots import plot_forces, plot_modulus

    config, thickness, depth_max = _base_config(overrides)
    depths = depth_max * DEPTH_FRACTIONS[quick]
    operating = OPERATING_DEPTHS[quick]
    cases = _cases(quick, thickness)
    with atomic_directory(out_dir) as tmp:
        records = _sweep(tmp, study_cases(quick, overrides), progress, executor, workers, dask)
        curves = {
            c: records[c].series["force_N"]
            for c, _ in cases
            if c in records and "force_N" in records[c].series
        }
        modulus = records["modulus_vs_operating_depth"].series
        closed = closed_forms(depths, config, thickness, records, modulus)
        metrics = tissue_metrics(depths, config, thickness, records, curves, closed, modulus)
        _write_tables(tmp, depths, curves, closed)
        plot_forces(tmp / "force_depth.png", depths, config, thickness, curves, closed, metrics)
        plot_modulus(tmp / "modulus_calibration.png", config, closed["modulus"])
        summary = _summary(quick, config, thickness, depths, operating, cases, metrics)
        write_json(tmp / "summary.json", summary)
    return summary


def study_cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """A case per curve, every contact field but the model and thickness fixed (checked)."""
    config, thickness, depth_max = _base_config(overrides)
    cases = _cases(quick, thickness)
    fixed = {
        f"contact.{f.name}": getattr(config, f.name)
        for f in dataclasses.fields(config)
        if f.name not in ("model", "tissue_thickness")
    }
    depths = depth_max * DEPTH_FRACTIONS[quick]
    fixed.update(depths=depths.tolist(), operating_depths=OPERATING_DEPTHS[quick].tolist())
    space = CaseList([p for _, p in cases], ids=[c for c, _ in cases])
    return StudyCases(curve_case, space, fixed)


def _sweep(tmp: Path, spec: StudyCases, progress, executor, workers, dask) -> dict:
    """Every curve on the sweep engine (into `tmp`/sweep): the records by case id."""
    sweep = run_sweep(
        spec.fn,
        spec.space,
        tmp / "sweep",
        executor=executor,
        workers=workers,
        dask=dask,
        fixed=spec.fixed,
        progress=progress,
        label=NAME,
    )
    sweep.raise_if_failed(NAME)
    return {r.id: r for r in sweep}


def _write_tables(tmp: Path, depths, curves: dict, closed: dict) -> None:
    """force_depth.csv and modulus_vs_operating_depth.csv."""
    write_csv(
        tmp / "force_depth.csv",
        {
            "depth_m": depths,
            **{f"F_{c}_N": f for c, f in curves.items()},
            **{f"{k}_N": v for k, v in closed.items() if k != "modulus"},
        },
    )
    write_csv(tmp / "modulus_vs_operating_depth.csv", closed["modulus"])


def _summary(quick: bool, config, thickness: float, depths, operating, cases, metrics) -> dict:
    """What the study writes as summary.json."""
    return {
        "study": NAME,
        "quick": quick,
        "parameters": {
            "contact": dataclasses.asdict(config),
            "tissue_thickness_of_bone_cases_m": thickness,
            "tool_radius_m": TOOL_SPHERE_RADIUS,
            "sphere": dataclasses.asdict(SPHERE),
            "zsurface_patch": dataclasses.asdict(Z_PATCH),
            "fine_tool_resolution_hint_m": FINE_TOOL_HINT,
            "depths_m": depths.tolist(),
            "operating_depths_m": operating.tolist(),
            "friction": "0 (static_normal_force default: the normal law alone)",
            "cases": {c: p for c, p in cases},
        },
        "metrics": metrics,
        "files": [
            "force_depth.csv",
            "modulus_vs_operating_depth.csv",
            "force_depth.png",
            "modulus_calibration.png",
            "sweep/cases.csv",
        ],
        "provenance": provenance(),
    }


def claims(summary: dict) -> list[ClaimResult]:
    """None: this study illustrates law (9) and its hydroelastic calibration."""
    return []


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(),
    run=run,
    claims=claims,
    typical_seconds=(59, 10),
    cases=study_cases,
)
