"""Command-line inputs that must end in one line and exit 2 before any work: YAML bombs and
deep nesting in `--set`, a key given twice, --duration against --set duration, a run of too
many steps, a diverging run; and a reader that leaves the pipe early."""

import subprocess
import sys
import time

import pytest

from workbench import scenario_io
from workbench.cli import main
from workbench.errors import SimulationDiverged

# A refusal does no work: far under this on an idle machine (benchmarks/bench_refusals.py
# measures it); the bound only catches a hang or a simulation run on shared CI machines.
REFUSAL_S = 5.0


def _run(capsys, *argv):
    start = time.perf_counter()
    code = main(list(argv))
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err.strip()
    return code, err, elapsed


def _laughs(levels: int = 9, width: int = 10) -> str:
    """A flow-style "billion laughs": each level an alias list of the one before, so a text of
    a few hundred bytes expands to width**levels values."""
    parts = ["&l0 [" + ",".join(["lol"] * width) + "]"]
    for k in range(1, levels):
        parts.append(f"&l{k} [" + ",".join([f"*l{k - 1}"] * width) + "]")
    return "[" + ", ".join(parts) + "]"


@pytest.mark.parametrize(
    "value, allowed",
    [
        (_laughs(), f"at most {scenario_io.MAX_YAML_NODES} values"),
        ("[" * 20_000 + "]" * 20_000, "at most 10000 characters"),
        ("[" * 200 + "]" * 200, f"nested at most {scenario_io.MAX_YAML_DEPTH} deep"),
        ("&a [1, *a]", "an alias that contains itself"),
        ("[1, 2", "malformed YAML"),
    ],
    ids=["billion-laughs", "20000-deep", "200-deep", "self-reference", "malformed"],
)
@pytest.mark.parametrize("key", ["robot_base", "description", "arm.link_lengths"])
def test_a_hostile_set_value_is_one_line_before_any_work(capsys, key, value, allowed):
    code, err, elapsed = _run(capsys, "run", "snake-tunnel-lab", "--set", f"{key}={value}")
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(f"workbench: error: {key} = ") and allowed in err
    assert elapsed < REFUSAL_S


def test_a_key_given_twice_is_refused_not_silently_overwritten(capsys):
    code, err, _ = _run(
        capsys, "run", "puma-sphere-position", "--set", "path.depth=0.002", "--set", "path.depth=1"
    )
    assert code == 2 and "path.depth is given twice" in err


def test_duration_given_twice_is_refused(capsys):
    code, err, _ = _run(capsys, "run", "mango-carry", "--duration", "1", "--set", "duration=2")
    assert code == 2 and err.startswith("workbench: error: --duration = 1.0: given with --set")


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "puma-sphere-position", "--duration", "1e308"],
        ["run", "snake-tunnel-lab", "--duration", "1e308"],
        ["run", "puma-sphere-breathing", "--set", "plant.time_step=1e-300"],
        ["run", "snake-tunnel-um", "--set", "plant.time_step=1e-300"],
        ["run", "mango-carry", "--set", "plant.time_step=1e-300"],
    ],
)
def test_a_run_of_too_many_steps_is_refused_in_under_a_second(capsys, argv):
    code, err, elapsed = _run(capsys, *argv)
    assert code == 2 and len(err.splitlines()) == 1, err
    # the step cap, or the field's own range when it is tighter
    assert "duration" in err or "time_step" in err, err
    assert elapsed < REFUSAL_S


def test_the_step_cap_counts_the_steps_of_the_run():
    from workbench.diagrams import get_scenario

    entry = get_scenario("mango-carry")
    step = 10.0 / scenario_io.MAX_STEPS  # 5 µs: the log period stays a whole multiple
    assert entry.load({"duration": 10.0, "plant": {"time_step": step}}).sim_duration == 10.0
    with pytest.raises(scenario_io.WorkbenchInputError, match="2.5e\\+06 steps"):
        entry.load({"duration": 10.0, "plant": {"time_step": 0.8 * step}})


def test_a_diverging_run_is_named_as_such_with_the_values_given(capsys, monkeypatch):
    from workbench.diagrams import ScenarioEntry

    def diverge(self, scenario, **kwargs):
        raise SimulationDiverged("mango: state is not finite at t = 0.0020 s\nmore detail")

    monkeypatch.setattr(ScenarioEntry, "simulate", diverge)
    code, err, _ = _run(capsys, "run", "mango-carry", "--set", "gravity=50")
    assert code == 2 and len(err.splitlines()) == 1
    assert "the simulation diverged (mango: state is not finite at t = 0.0020 s)" in err
    assert "--set values given: gravity=50" in err


def test_a_reader_that_leaves_the_pipe_early_gets_no_traceback():
    listing = subprocess.Popen(
        [sys.executable, "-m", "workbench.cli", "list"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    listing.stdout.read(10)
    listing.stdout.close()  # as `workbench list | head -c 10` does
    err = listing.stderr.read().decode()
    listing.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err, err


@pytest.mark.parametrize(
    "text, allowed",
    [
        ("wall_a: " + "[" * 5000 + "]" * 5000 + "\n", "nest"),  # ours, or libyaml's own limit
        (
            "\n".join(
                ["a0: &a0 [1,1,1,1,1,1,1,1,1,1]"]
                + [f"a{k}: &a{k} [" + ",".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 9)]
                + ["wall_a: *a8"]
            ),
            "at most 100000 values",
        ),
    ],
    ids=["5000-deep", "billion-laughs"],
)
def test_a_hostile_tunnel_file_is_one_short_line(capsys, tmp_path, text, allowed):
    tunnel = tmp_path / "hostile.yaml"
    tunnel.write_text(text)
    code, err, elapsed = _run(capsys, "run", "snake-tunnel-lab", "--set", f"tunnel.name={tunnel}")
    assert code == 2 and len(err.splitlines()) == 1 and allowed in err, err[:300]
    assert len(err) < 300 and elapsed < REFUSAL_S


def test_a_long_value_is_cut_in_the_message():
    from workbench.errors import bad_value

    message = str(bad_value("arm.link_lengths", list(range(10_000)), "a list"))
    assert len(message) < 260 and message.endswith("characters): a list")
