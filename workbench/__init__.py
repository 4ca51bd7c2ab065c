"""Model-based design workbench for manipulators in constrained spaces (on Drake).

References of the form "eq. (N)", "Table N" and "C#" point to I. A. Orlov's dissertation
*Motion synthesis of manipulation systems for spaces with complex constraints* (Keldysh
Institute of Applied Mathematics, Moscow, 2013): its equations, tables and figures by their
own numbers, and the claims C1–C9 as `workbench.claims` lists them.

The installed distribution holds this one package: the chapters' Diagrams, the studies and
the model files are its subpackages `workbench.diagrams`, `workbench.studies` and
`workbench.models`. The repository keeps them in folders of their own at the top
(`diagrams/`, `studies/`, `sdf/`); pyproject.toml maps them into the wheel, and in a source
checkout the finder below gives them the same names.
"""

import importlib.abc
import importlib.util
import sys
from pathlib import Path

__version__ = "0.2.0"

_CHECKOUT = Path(__file__).resolve().parent.parent
_BESIDE = {
    "workbench.diagrams": "diagrams",
    "workbench.studies": "studies",
    "workbench.models": "sdf",
}


class _CheckoutFinder(importlib.abc.MetaPathFinder):
    """Finds `workbench.diagrams`, `.studies` and `.models` in the checkout's top folders."""

    def find_spec(self, fullname, path=None, target=None):
        folder = _BESIDE.get(fullname)
        if folder is None:
            return None
        init = _CHECKOUT / folder / "__init__.py"
        if not init.is_file():
            return None
        return importlib.util.spec_from_file_location(
            fullname, init, submodule_search_locations=[str(init.parent)]
        )


# An installed wheel has the subpackages inside this folder; only a checkout needs the finder.
# It goes first: the folders beside the `workbench/` actually imported must win over what an
# editable install of another checkout maps the same names to.
if not (Path(__file__).parent / "diagrams").is_dir() and (_CHECKOUT / "diagrams").is_dir():
    if not any(isinstance(f, _CheckoutFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _CheckoutFinder())
