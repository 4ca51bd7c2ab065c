"""The one exception type for bad user input.

The CLI turns a `WorkbenchInputError` into a one-line message and exit code 2; everything
else is a bug and keeps its traceback.
"""


class WorkbenchInputError(ValueError):
    """Bad input from a user: a parameter, its value, and what is allowed.

    Build messages with `bad_value` so every error reads the same way.
    """


def bad_value(parameter: str, value, allowed: str) -> WorkbenchInputError:
    """Returns an error saying `parameter = value` is not allowed and what is (a value of
    over 200 characters is cut, so a hostile one cannot flood the terminal)."""
    text = repr(value)
    if len(text) > _VALUE_CHARS:
        text = text[: _VALUE_CHARS - 20] + f"... ({len(text)} characters)"
    return WorkbenchInputError(f"{parameter} = {text}: {allowed}")


_VALUE_CHARS = 200


class UnreachablePoseError(WorkbenchInputError):
    """A requested end-effector pose has no inverse-kinematics solution.

    The message names the pose (its position) and why it is out of reach, e.g. the
    wrist-centre distance against the arm's reach range, or the joint limits.
    """


class SimulationDiverged(RuntimeError):
    """The state became non-finite (or the solver failed) during a run: the scenario's
    values make it unstable (the CLI names the values given)."""


class StudyIncomplete(RuntimeError):
    """Some cases of a study failed; the finished ones are kept.

    `summary` is what the study's folder gets as summary.json in place of the full one
    (`complete: false`, every case with its status); `workbench.outputs.atomic_directory`
    writes it and moves the folder into place before the error goes on.
    """

    def __init__(self, message: str, summary: dict):
        super().__init__(message)
        self.summary = summary


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl+C, so temporary folders and workers are cleaned up."""
