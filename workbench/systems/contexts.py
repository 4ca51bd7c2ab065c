"""Setting a system's parameters or state from either its own context or a root context."""

from __future__ import annotations

from pydrake.systems.framework import Context, System


def own_context(system: System, context: Context) -> Context:
    """`context` if it is `system`'s own, else `system`'s subcontext of the root `context`.

    Setters accept either, so a sweep or a Diagram builder can set gains, pressures or
    parameters on the Simulator's root context directly."""
    try:
        system.ValidateContext(context)
        return context
    except RuntimeError:
        return system.GetMyMutableContextFromRoot(context)
