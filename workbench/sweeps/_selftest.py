"""Case functions for the sweep engine's own tests (importable by every worker).

They live in the package, not in tests/, because process and Dask workers import a case
function by module name and tests/ is not a package.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from workbench.sweeps.results import CaseResult


def closed_form(params: dict) -> CaseResult:
    """f = x² + 3y, g = sin(x)·y, and the series s(t) = x·t + y on t ∈ [0, 1]."""
    x, y = float(params["x"]), float(params["y"])
    t = np.linspace(0.0, 1.0, 5)
    return CaseResult(
        metrics={"f": x * x + 3.0 * y, "g": math.sin(x) * y},
        series={"t": t, "s": x * t + y},
    )


def sleeper(params: dict) -> dict:
    """Sleeps `delay` seconds, so completion order differs from declared order."""
    time.sleep(float(params["delay"]))
    return {"k2": float(params["k"]) ** 2}


def faulty(params: dict) -> dict:
    """mode: "ok" | "raise" (ValueError) | "nan" (NaN metric) | "solver" | "crash"."""
    mode = params["mode"]
    if mode == "raise":
        raise ValueError(f"bad case {params['k']}\nsecond line")
    if mode == "solver":
        # The message Drake's SAP solver raises (as a RuntimeError) when it gives up.
        raise RuntimeError("The SAP solver failed to converge at simulation time = 0.25.")
    if mode == "crash":
        os._exit(3)  # a worker that dies without reporting (as on a segfault)
    value = math.nan if mode == "nan" else float(params["k"])
    return {"value": value, "twice": 2.0 * float(params["k"])}


def counted(params: dict) -> CaseResult:
    """Appends k to the file `calls`, so a test counts the cases that ran; raises ValueError
    at k == `fail`, and KeyboardInterrupt (an interrupted sweep) at the k written in the file
    `calls` + ".stop" while that file exists. Metrics and series of every kind a case can
    return, with floats whose every bit counts."""
    k = int(params["k"])
    stop = params["calls"] + ".stop"
    if os.path.exists(stop) and int(open(stop).read()) == k:
        raise KeyboardInterrupt
    with open(params["calls"], "a") as f:
        f.write(f"{k}\n")
    if params.get("fail") == k:
        raise ValueError(f"case {k} fails")
    x = (k + float(params.get("offset", 0.0))) / 7.0
    t = np.linspace(0.0, 1.0, 9)
    return CaseResult(
        metrics={
            "third": x,
            "e": math.exp(x) * 1e-310,  # subnormal
            "neg_zero": -0.0,
            "inf": math.inf,
            "even": k % 2 == 0,
            "big": 3**40 + k,
            "name": f"k{k}",
            "none": None,
        },
        series={"t": t, "s": np.sin(x * t) / 3.0, "pair": np.column_stack([t * x, t / 3.0])},
    )


def environment(params: dict) -> dict:
    """The worker's allocator variables ("" where unset) and its pid."""
    return {
        "ld_preload": os.environ.get("LD_PRELOAD", ""),
        "glibc_tunables": os.environ.get("GLIBC_TUNABLES", ""),
        "pid": os.getpid(),
    }


def worker_pid(params: dict) -> dict:
    """The id of the process that ran the case."""
    time.sleep(0.01)
    return {"pid": os.getpid()}


_PENDULUM_URDF = """<robot name="pendulum">
  <link name="bob">
    <inertial><origin xyz="0 0 -{length}"/><mass value="{mass}"/>
      <inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="pin" type="continuous">
    <parent link="world"/><child link="bob"/><axis xyz="0 1 0"/>
  </joint>
</robot>"""


def pendulum(params: dict) -> CaseResult:
    """Builds a 1-DOF point-mass pendulum MultibodyPlant in the worker, simulates it.

    params: theta0 [rad], length [m], duration [s]. Metrics: final angle θ(T) [rad].
    """
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    Parser(plant).AddModelsFromString(
        _PENDULUM_URDF.format(length=params["length"], mass=1.0), "urdf"
    )
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-8)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, [params["theta0"]])
    simulator.AdvanceTo(params["duration"])
    return CaseResult(metrics={"theta_final": float(plant.GetPositions(plant_context)[0])})
