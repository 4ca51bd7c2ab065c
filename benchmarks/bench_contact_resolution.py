"""Convergence of the hydroelastic tissue sphere over its mesh resolution hint.

For each `tissue_resolution_hint` of the compliant R = 0.12 m sphere: the static normal force
of the rigid r = 0.03 m tool at the operating depth (2 mm) at one fixed modulus (the one
calibrated on the finest mesh), relative to the finest mesh; the number of contact polygons;
and the wall time per SAP step of a tool pressed at that depth. ContactConfig's default hint
is the coarsest within 2 % of the finest.

    python benchmarks/bench_contact_resolution.py

writes benchmarks/results/contact_resolution.json.
"""

import json
import time
from dataclasses import replace
from pathlib import Path

from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench.contact.calibration import TOOL_SPHERE_RADIUS, calibrate_hydroelastic_modulus
from workbench.contact.config import ContactConfig
from workbench.contact.surfaces import SphereSurface
from workbench.contact.tissue import AddTissue, AddToolSphereContact

HINTS = (0.08, 0.04, 0.02, 0.01, 0.005, 0.0025)  # [m], coarsest first
TOOL_HINTS = (0.004, 0.002, 0.001)  # [m], at the chosen tissue hint
STEPS = 200
TOLERANCE = 0.02
RESULTS = Path(__file__).parent / "results" / "contact_resolution.json"


def time_per_step(config: ContactConfig, surface: SphereSurface) -> tuple[float, int]:
    """Wall time per SAP step [s] and contact polygons of a tool held at operating depth."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"), builder
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    AddTissue(plant, surface, config)
    # So heavy that the tissue cannot push it out over the timed steps: steady contact.
    tool = plant.AddRigidBody("tool", SpatialInertia.SolidSphereWithMass(1e7, TOOL_SPHERE_RADIUS))
    AddToolSphereContact(plant, tool, RigidTransform(), TOOL_SPHERE_RADIUS, config)
    p_WS, nu = surface.reference_contact()
    frame = plant.AddFrame(
        FixedOffsetFrame(
            "touching", plant.world_frame(), RigidTransform(p_WS + TOOL_SPHERE_RADIUS * nu)
        )
    )
    joint = plant.AddJoint(PrismaticJoint("press", frame, tool.body_frame(), -nu))
    joint.set_default_translation(config.operating_depth)
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    simulator.AdvanceTo(0.002)  # warm-up: allocations, first contact surface
    start = time.perf_counter()
    simulator.AdvanceTo(0.002 + STEPS * 1e-3)
    elapsed = (time.perf_counter() - start) / STEPS
    results = plant.get_contact_results_output_port().Eval(context)
    polygons = sum(
        results.hydroelastic_contact_info(i).contact_surface().num_faces()
        for i in range(results.num_hydroelastic_contacts())
    )
    return elapsed, polygons


def main() -> dict:
    surface = SphereSurface()
    base = ContactConfig()
    depth = base.operating_depth
    rows = []
    for hint in HINTS:
        config = replace(base, tissue_resolution_hint=hint)
        start = time.perf_counter()
        modulus = calibrate_hydroelastic_modulus(
            surface, TOOL_SPHERE_RADIUS, depth, base.stiffness, config
        )
        calibration_time = time.perf_counter() - start
        step_time, polygons = time_per_step(config, surface)
        rows.append(
            dict(
                hint=hint,
                modulus=modulus,
                calibration_time_s=calibration_time,
                time_per_step_s=step_time,
                contact_polygons=polygons,
            )
        )
    finest = rows[-1]["modulus"]
    for row in rows:
        # F is linear in E: at the finest mesh's modulus, F(hint) = c·δ₀·E_finest/E(hint).
        row["force_at_finest_modulus_N"] = base.stiffness * depth * finest / row["modulus"]
        row["relative_to_finest"] = finest / row["modulus"] - 1.0
    chosen = next(r["hint"] for r in rows if abs(r["relative_to_finest"]) <= TOLERANCE)

    tool_rows = []
    for tool_hint in TOOL_HINTS:
        config = replace(base, tissue_resolution_hint=chosen, tool_resolution_hint=tool_hint)
        modulus = calibrate_hydroelastic_modulus(
            surface, TOOL_SPHERE_RADIUS, depth, base.stiffness, config
        )
        step_time, polygons = time_per_step(config, surface)
        tool_rows.append(
            dict(
                tool_hint=tool_hint,
                modulus=modulus,
                time_per_step_s=step_time,
                contact_polygons=polygons,
            )
        )
    finest_tool = tool_rows[-1]["modulus"]
    for row in tool_rows:
        row["relative_to_finest"] = finest_tool / row["modulus"] - 1.0

    report = dict(
        depth_m=depth,
        tool_radius_m=TOOL_SPHERE_RADIUS,
        tolerance=TOLERANCE,
        tissue_hints=rows,
        chosen_tissue_hint=chosen,
        default_tool_hint=base.tool_resolution_hint,
        tool_hints=tool_rows,
    )
    print(f"tissue sphere R = {surface.radius} m, tool r = {TOOL_SPHERE_RADIUS} m, depth {depth} m")
    print(f"{'hint [m]':>9} {'E [Pa]':>11} {'F/F_finest-1':>13} {'polygons':>9} {'us/step':>9}")
    for r in rows:
        print(
            f"{r['hint']:9.4f} {r['modulus']:11.4g} {r['relative_to_finest']:+13.4f} "
            f"{r['contact_polygons']:9d} {1e6 * r['time_per_step_s']:9.1f}"
        )
    print(f"chosen tissue_resolution_hint = {chosen} m (coarsest within {TOLERANCE:.0%})")
    print(f"{'tool hint':>9} {'E [Pa]':>11} {'F/F_finest-1':>13} {'polygons':>9} {'us/step':>9}")
    for r in tool_rows:
        print(
            f"{r['tool_hint']:9.4f} {r['modulus']:11.4g} {r['relative_to_finest']:+13.4f} "
            f"{r['contact_polygons']:9d} {1e6 * r['time_per_step_s']:9.1f}"
        )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
