"""The wheel holds one package, `workbench`, with every subpackage of the checkout."""

import tomllib
from pathlib import Path

import workbench
from workbench.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_subpackage_of_the_checkout_is_in_the_wheel():
    setuptools = _pyproject()["tool"]["setuptools"]
    mapped = setuptools["package-dir"]
    found = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for p in (ROOT / "workbench").rglob("__init__.py")
    }
    for name, folder in mapped.items():
        found |= {
            name + "".join("." + part for part in p.parent.relative_to(ROOT / folder).parts)
            for p in (ROOT / folder).rglob("__init__.py")
        }
    assert sorted(setuptools["packages"]) == sorted(found)
    assert {name.split(".")[0] for name in setuptools["packages"]} == {"workbench"}


def test_the_version_is_in_one_place_and_the_command_prints_it(capsys):
    assert _pyproject()["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "workbench.__version__"
    }
    try:
        main(["--version"])
    except SystemExit as e:
        assert e.code == 0
    assert capsys.readouterr().out.strip() == f"workbench {workbench.__version__}"


def test_the_top_folders_import_only_under_workbench():
    import importlib
    import sys

    import pytest

    sys.path.insert(0, str(ROOT))
    try:
        for name in ("diagrams", "studies", "sdf"):
            with pytest.raises(
                ImportError, match=f"workbench.{'models' if name == 'sdf' else name}"
            ):
                importlib.import_module(name)
            sys.modules.pop(name, None)
    finally:
        sys.path.remove(str(ROOT))
