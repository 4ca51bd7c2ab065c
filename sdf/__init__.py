"""SDFormat models of the workbench, shipped as package data.

Models reference each other as ``package://workbench_models/...``; `package_xml()` gives the
manifest to hand to Drake's `PackageMap`.
"""

if not __name__.startswith("workbench."):
    raise ImportError("import this folder as workbench.models (pyproject.toml maps it there)")

from pathlib import Path

PACKAGE_NAME = "workbench_models"


def package_xml() -> Path:
    """Path to this folder's package.xml."""
    return Path(__file__).with_name("package.xml")
