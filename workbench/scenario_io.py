"""Typed scenarios: YAML files read into dataclasses, with ``--set key=value`` overrides.

Every chapter describes a run as a `@dataclass` schema (fields documented with units). A
scenario file is YAML read by `pydrake.common.yaml.yaml_load_typed`; overrides from the
command line use dotted keys (``contact.model=kelvin_voigt``, ``path.depth=0.003``) and YAML
values. Whatever goes wrong becomes one `WorkbenchInputError` line that names the key, the
value and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from pathlib import Path

import numpy as np
import yaml as _pyyaml  # PyYAML ships with drake; used only for its parse errors' type.
from pydrake.common.schema import Rotation, Transform
from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

from workbench.errors import WorkbenchInputError, bad_value

# libyaml's composer when PyYAML was built with it: 6x faster on a 200 kB tunnel file.
_COMPOSER = getattr(_pyyaml, "CSafeLoader", _pyyaml.SafeLoader)

MAX_VALUE_CHARS = 10_000
"""The longest `--set` value (a list of a few hundred numbers fits)."""

MAX_YAML_DEPTH = 32
"""The deepest nesting of mappings and lists read from YAML (a scenario nests four deep)."""

MAX_YAML_NODES = 100_000
"""The most values a YAML text may expand to, aliases counted each time they are used: a
"billion laughs" text of a few hundred bytes would otherwise expand to gigabytes."""


def parse_overrides(items: typing.Iterable[str]) -> dict[str, object]:
    """Turns ``["a.b=1", "c=x"]`` into ``{"a.b": 1, "c": "x"}`` (values parsed as YAML).

    A key given twice is refused rather than silently keeping the last value.
    """
    overrides: dict[str, object] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise bad_value("--set", item, "expected key=value, e.g. path.depth=0.003")
        if key in overrides:
            raise bad_value("--set", item, f"{key} is given twice; give each key once")
        if len(text) > MAX_VALUE_CHARS:
            raise bad_value(
                key, text[:40] + "...", f"a value of at most {MAX_VALUE_CHARS} characters"
            )
        overrides[key] = load_yaml(f"v: {text}", key, text)["v"] if text.strip() else ""
    return overrides


def load_yaml(text: str, what: str, name: str):
    """`text` parsed as YAML (Drake's loader) once its shape is known to be bounded
    (`check_yaml_shape`). Anything else is one line naming `what` and `name`."""
    check_yaml_shape(text, what, name)
    try:
        return yaml_load(data=text)
    except _pyyaml.YAMLError as e:
        raise bad_value(what, _short(name), f"malformed YAML: {_first_line(e)}") from None


def check_yaml_shape(text: str, what: str, name: str) -> None:
    """Raises one line naming `what` and `name` unless `text` is YAML at most
    `MAX_YAML_DEPTH` deep, of at most `MAX_YAML_NODES` values with aliases expanded, with no
    alias that contains itself (it is composed, never constructed, to find out)."""
    try:
        root = _pyyaml.compose(text, Loader=_COMPOSER)
    except _pyyaml.YAMLError as e:
        raise bad_value(what, _short(name), f"malformed YAML: {_first_line(e)}") from None
    except RecursionError:
        raise bad_value(what, _short(name), f"YAML nested at most {MAX_YAML_DEPTH} deep") from None
    _check_yaml_shape(root, what, name)


def _check_yaml_shape(root, what: str, name: str) -> None:
    count = 0
    stack = [(root, 0, ())]
    while stack:
        node, depth, path = stack.pop()
        count += 1
        if count > MAX_YAML_NODES:
            raise bad_value(
                what, _short(name), f"YAML of at most {MAX_YAML_NODES} values (aliases expanded)"
            )
        if depth > MAX_YAML_DEPTH:
            raise bad_value(what, _short(name), f"YAML nested at most {MAX_YAML_DEPTH} deep")
        if isinstance(node, _pyyaml.SequenceNode):
            children = node.value
        elif isinstance(node, _pyyaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            continue
        if id(node) in path:
            raise bad_value(what, _short(name), "YAML without an alias that contains itself")
        inner = (*path, id(node))
        stack += [(child, depth + 1, inner) for child in children]


def _short(text: str) -> str:
    return text if len(text) <= 60 else text[:57] + "..."


HEADER_KEYS = ("chapter", "base")
"""Keys of a scenario file that are not fields of its schema: `chapter` routes the file to its
chapter's schema, `base` names the registered scenario a file starts from
(`workbench.diagrams.resolve_scenario`)."""


MAX_FILE_BYTES = 1_000_000
"""The largest YAML file read (a scenario or a tunnel is a few kB)."""


def read_yaml_text(filename: Path | str, what: str) -> str:
    """A user's YAML file as text; raises one line naming `what` and the file if it cannot be
    read as one (missing, a folder, not UTF-8 text, a NUL byte, too large)."""
    filename = Path(filename)
    try:
        if filename.stat().st_size > MAX_FILE_BYTES:
            raise bad_value(what, str(filename), f"a file of at most {MAX_FILE_BYTES} bytes")
        text = filename.read_text(encoding="utf-8")
    except OSError as e:
        raise bad_value(what, str(filename), f"cannot be read ({e.strerror})") from None
    except UnicodeDecodeError:
        raise bad_value(what, str(filename), "a UTF-8 text file") from None
    if "\x00" in text:
        raise bad_value(what, str(filename), "a text file (it holds a NUL byte)")
    return text


def yaml_error(what: str, filename: Path | str, error: Exception):
    """One line for a YAML file that does not parse (PyYAML's message, first line)."""
    return bad_value(what, Path(filename).name, f"malformed YAML: {_first_line(error)}")


YAMLError = _pyyaml.YAMLError


def read_mapping(filename: Path | str) -> dict:
    """A scenario file's YAML mapping (raises one line naming the file if it is not one).

    The file is read every time; what its text parses to is kept (`_MAPPINGS`): a sweep case
    finds its scenario by name, which reads the header of every registered file, and parsing
    them was a tenth of a second a case."""
    text = read_yaml_text(filename, "scenario file")
    if text in _MAPPINGS:
        return copy.deepcopy(_MAPPINGS[text])
    data = (load_yaml(text, "scenario file", Path(filename).name) or {}) if text.strip() else {}
    if not isinstance(data, dict):
        raise bad_value("scenario file", Path(filename).name, "must hold a YAML mapping of fields")
    if len(_MAPPINGS) >= _MAX_MAPPINGS:
        _MAPPINGS.pop(next(iter(_MAPPINGS)))
    _MAPPINGS[text] = copy.deepcopy(data)
    return data


#: Parsed scenario files by their text (a file's name and place do not change what it says).
_MAPPINGS: dict[str, dict] = {}
_MAX_MAPPINGS = 64


def read_header(filename: Path | str) -> dict:
    """A scenario file's `chapter`, `base` and `description`, for listings: an unreadable file gives a
    description that says so (and no chapter) instead of raising."""
    try:
        data = read_mapping(filename)
    except WorkbenchInputError as e:
        return {"description": f"(unreadable: {str(e)[:80]})"}
    return {k: data[k] for k in ("chapter", "base", "description") if k in data}


def typed_overrides(schema: type, overrides: dict[str, object]) -> dict[str, object]:
    """`overrides` with each value given the type of the field its dotted key names (YAML 1.1
    reads 3e1 as a string; a number field takes it as 30.0), so what a study reads from them
    is typed. Keys that name no field are passed on unchanged for the loader to reject."""
    typed = {}
    for key, value in overrides.items():
        field_type = _field_type(schema, key)
        if field_type is not None and _wants_float(field_type):
            value = _as_float(value)
        typed[key] = value
    return typed


def _field_type(schema: type, dotted: str):
    node = schema
    field_type = None
    for part in dotted.split("."):
        if node is None or part not in _fields(node):
            return None
        field_type = _fields(node)[part]
        node = _nested_schema(field_type)
    return field_type


def load_scenario(
    schema: type,
    filename: Path | str,
    overrides: dict[str, object] | None = None,
    *,
    base: Path | str | None = None,
):
    """Reads `filename` as `schema`, applies dotted `overrides`, validates, and returns it.

    With `base`, the fields of `filename` are laid over those of the file `base`
    (`merge_fields`) before the overrides. The header keys (`chapter`, `base`) are dropped:
    they say which schema, not what is in it. The schema's `validate()` method (if any) is
    called last, so range checks live beside the fields they guard.
    """
    data = _fields_of(filename)
    if base is not None:
        data = merge_fields(_fields_of(base), data)
    for key, value in (overrides or {}).items():
        _set_dotted(schema, data, key, _plain(value))
    _check_keys(schema, data, prefix="")  # the file's keys and those inside override values
    _check_types(schema, data, prefix="")
    scenario = _load_typed(schema, data)
    validate = getattr(scenario, "validate", None)
    if validate is not None:
        validate()
    check_log_samples(scenario)
    check_steps(scenario)
    return scenario


def _fields_of(filename: Path | str) -> dict:
    data = read_mapping(filename)
    for key in HEADER_KEYS:
        data.pop(key, None)
    return data


def merge_fields(base: dict, over: dict) -> dict:
    """`over` laid on `base` field by field: a mapping merges into the base's mapping of the same
    key, so a file can change `path.depth` alone; anything else replaces the base's value
    whole (a list: `robots`, a knot list; a number; a rotation of another `!tag`, whose fields
    would not mix)."""
    merged = dict(base)
    for key, value in over.items():
        old = merged.get(key)
        if (
            isinstance(value, dict)
            and isinstance(old, dict)
            and value.get("_tag") == old.get("_tag")
        ):
            merged[key] = merge_fields(old, value)
        else:
            merged[key] = value
    return merged


MAX_STEPS = 2_000_000
"""The most plant steps one run may take (duration / plant.time_step): 2000 s of simulated
time at chapter 1's 1 ms step, some minutes of wall time; more is a typo, not a study."""


MAX_LOG_SAMPLES = 500_000
"""The most samples one logger may take over a run (duration / log_period): a few hundred MB
of logs at most; a finer log is a typo, not a study."""


def check_log_samples(scenario) -> None:
    """One line when the loggers would take more than `MAX_LOG_SAMPLES` samples (a chapter
    whose samples are large, as the snake's with many links, caps them tighter itself)."""
    period = getattr(scenario, "log_period", None)
    duration = getattr(scenario, "sim_duration", None)
    if period is None or duration is None or not period > 0:
        return
    if not duration / period <= MAX_LOG_SAMPLES:
        raise bad_value(
            "log_period",
            period,
            f"at least {duration / MAX_LOG_SAMPLES:.3g} s: {duration:g} s in at most "
            f"{MAX_LOG_SAMPLES:,} log samples",
        )


def check_steps(scenario) -> None:
    """One line when the run would take more than `MAX_STEPS` steps (a duration of 1e308 s or
    a step of 1e-300 s would otherwise run, or allocate, for ever)."""
    plant = getattr(scenario, "plant", None)
    duration = getattr(scenario, "sim_duration", None)
    if plant is None or duration is None or not plant.time_step > 0:
        return
    steps = duration / plant.time_step
    if not steps <= MAX_STEPS:
        raise bad_value(
            "duration / plant.time_step",
            f"{duration:g} s / {plant.time_step:g} s = {steps:.3g} steps",
            f"at most {MAX_STEPS:,} steps: a shorter duration or a larger plant.time_step",
        )


def scenario_to_dict(scenario) -> dict:
    """The plain-data form of a scenario (for summary.json, and as `dump_scenario` text the
    scenario.yaml of a run folder): dataclasses and Drake's config structs (`plant`,
    `simulator`) as mappings of their fields, in the schema's order."""
    return _plain_data(scenario)


class _ScenarioDumper(_pyyaml.SafeDumper):
    """Writes plain scenario data as the YAML it was read from: a mapping with a `_tag` (how
    Drake's reader returns `!Rpy {deg: ...}`) gets its tag back; mappings as blocks, a list of
    numbers on one line (Drake's own style)."""

    def represent_dict(self, data):
        tag = data.get("_tag", "tag:yaml.org,2002:map")
        items = {k: v for k, v in data.items() if k != "_tag"}
        return self.represent_mapping(tag, items, flow_style=not items or None)

    def represent_list(self, data):
        flat = all(not isinstance(v, (dict, list)) for v in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)


_ScenarioDumper.add_representer(dict, _ScenarioDumper.represent_dict)
_ScenarioDumper.add_representer(list, _ScenarioDumper.represent_list)


def dump_scenario(data: dict) -> str:
    """`scenario_to_dict`'s plain data as YAML text that `load_scenario` reads back to the same
    scenario, keys in the order given (the schema's), floats written to the last digit."""
    return _pyyaml.dump(
        data, Dumper=_ScenarioDumper, sort_keys=False, default_flow_style=False, allow_unicode=True
    )


def _plain_data(value):
    if hasattr(value, "tolist"):  # numpy arrays (a schema Transform's translation)
        return value.tolist()
    if isinstance(value, Transform):
        return _transform_data(value)
    if _is_struct(type(value)):
        return {name: _plain_data(getattr(value, name)) for name in _fields(type(value))}
    if isinstance(value, (list, tuple)):
        return [_plain_data(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain_data(v) for k, v in value.items()}
    return value


def _transform_data(X: Transform) -> dict:
    """A schema Transform in the YAML data form it is read from (a rotation keeps its tag), so
    a written-out scenario loads back."""
    data = {"translation": np.asarray(X.translation).tolist()}
    rotation = X.rotation.value
    if isinstance(rotation, Rotation.Rpy):
        data["rotation"] = {"_tag": "!Rpy", "deg": np.asarray(rotation.deg).tolist()}
    elif isinstance(rotation, Rotation.AngleAxis):
        data["rotation"] = {
            "_tag": "!AngleAxis",
            "angle_deg": float(rotation.angle_deg),
            "axis": np.asarray(rotation.axis).tolist(),
        }
    return data


def _is_struct(t) -> bool:
    """A schema with named fields: a dataclass, or a Drake config struct (`__fields__`)."""
    return dataclasses.is_dataclass(t) or (isinstance(t, type) and hasattr(t, "__fields__"))


def _load_typed(schema: type, data: dict):
    try:
        return yaml_load_typed(schema=schema, data=yaml_dump(data))
    except (RuntimeError, ValueError, TypeError) as e:
        raise WorkbenchInputError(f"scenario: {_first_line(e)}") from None


def _fields(schema: type) -> dict[str, type]:
    if not dataclasses.is_dataclass(schema):  # a Drake config struct
        return {f.name: f.type for f in schema.__fields__}
    hints = typing.get_type_hints(schema)
    return {f.name: hints[f.name] for f in dataclasses.fields(schema)}


def _nested_schema(field_type) -> type | None:
    """The dataclass type of a field, if it is one (also through Optional)."""
    if _is_struct(field_type):
        return field_type
    if typing.get_origin(field_type) is list:
        return None
    args = [a for a in typing.get_args(field_type) if a is not type(None)]
    if len(args) == 1 and _is_struct(args[0]):
        return args[0]
    return None


def _check_keys(schema: type, data: dict, prefix: str) -> None:
    fields = _fields(schema)
    for key, value in data.items():
        if key not in fields:
            raise bad_value(
                "scenario key", prefix + str(key), f"unknown; allowed: {', '.join(fields)}"
            )
        nested = _nested_schema(fields[key])
        if nested is not None and isinstance(value, dict):
            _check_keys(nested, value, prefix=f"{prefix}{key}.")
        for i, item in _struct_items(fields[key], value):
            _check_keys(_item_schema(fields[key]), item, prefix=f"{prefix}{key}[{i}].")


def _item_schema(field_type) -> type | None:
    """The item type of a list-of-mappings field (`robots: list[MangoRobotConfig]`)."""
    if typing.get_origin(field_type) is list:
        (item,) = typing.get_args(field_type) or (object,)
        return item if _is_struct(item) else None
    return None


def _struct_items(field_type, value):
    """(index, item) of a list-of-mappings field's mapping items, for checking each."""
    if _item_schema(field_type) is None or not isinstance(value, list):
        return []
    return [(i, item) for i, item in enumerate(value) if isinstance(item, dict)]


_TYPE_WORDS = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}


def _value_fits(field_type, value) -> bool:
    """Whether a plain YAML value fits a field type (int fits float; bool fits nothing else)."""
    origin = typing.get_origin(field_type)
    if origin in (typing.Union, types.UnionType):
        return any(_value_fits(a, value) for a in typing.get_args(field_type))
    if field_type is type(None):
        return value is None
    if origin is list:
        (item,) = typing.get_args(field_type) or (object,)
        return isinstance(value, list) and all(_value_fits(item, v) for v in value)
    if _is_struct(field_type):
        return isinstance(value, dict)
    if field_type is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if field_type is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if field_type in (str, bool):
        return isinstance(value, field_type)
    return True


def _describe(field_type) -> str:
    origin = typing.get_origin(field_type)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_describe(a) for a in typing.get_args(field_type))
    if field_type is type(None):
        return "null"
    if origin is list:
        (item,) = typing.get_args(field_type) or (object,)
        return f"a list of {_describe(item).removeprefix('a ').removeprefix('an ')}s"
    if _is_struct(field_type):
        return "a mapping of fields"
    return _TYPE_WORDS.get(field_type, getattr(field_type, "__name__", str(field_type)))


def _as_float(value):
    """YAML 1.1 reads 1e-3 (no dot) as a string; take it as the number it means."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if isinstance(value, list):
        return [_as_float(v) for v in value]
    return value


def _wants_float(field_type) -> bool:
    args = [a for a in typing.get_args(field_type) if a is not type(None)]
    return (
        field_type is float
        or (typing.get_origin(field_type) is list and args == [float])
        or (len(args) == 1 and _wants_float(args[0]))
    )


def _check_types(schema: type, data: dict, prefix: str) -> None:
    for key, field_type in _fields(schema).items():
        if key not in data:
            continue
        if _wants_float(field_type):
            data[key] = _as_float(data[key])
        value = data[key]
        if not _value_fits(field_type, value):
            raise bad_value(prefix + key, value, f"expected {_describe(field_type)}")
        if field_type is Transform:
            _check_transform(prefix + key, value)
            continue
        nested = _nested_schema(field_type)
        if nested is not None and isinstance(value, dict):
            _check_types(nested, value, prefix=f"{prefix}{key}.")
        for i, item in _struct_items(field_type, value):
            _check_types(_item_schema(field_type), item, prefix=f"{prefix}{key}[{i}].")


_ROTATIONS = {"!Rpy": {"deg"}, "!AngleAxis": {"angle_deg", "axis"}, "!Identity": set()}
_POSE_HELP = (
    "a pose {translation: [x, y, z] m, rotation: !Rpy {deg: [roll, pitch, yaw]} "
    "or !AngleAxis {angle_deg: a, axis: [x, y, z]}}"
)


def _check_transform(key: str, value: dict) -> None:
    """A Drake schema Transform as YAML data, checked so that a bad one is one line naming the
    key (Drake's own errors name neither the key nor the value)."""
    for name in value:
        if name not in ("translation", "rotation"):
            raise bad_value(f"{key}.{name}", value[name], _POSE_HELP + " in the world frame")
    if "translation" in value and not _finite_numbers(value["translation"], 3):
        raise bad_value(f"{key}.translation", value["translation"], "[x, y, z], finite metres")
    rotation = value.get("rotation", {})
    if not isinstance(rotation, dict):
        raise bad_value(f"{key}.rotation", rotation, _POSE_HELP)
    tag = rotation.get("_tag", "!Identity" if not rotation else None)
    fields = {k for k in rotation if k != "_tag"}
    if tag not in _ROTATIONS or fields != _ROTATIONS[tag]:
        raise bad_value(f"{key}.rotation", rotation, _POSE_HELP)
    if tag == "!Rpy" and not _finite_numbers(rotation["deg"], 3):
        raise bad_value(
            f"{key}.rotation.deg", rotation["deg"], "[roll, pitch, yaw], finite degrees"
        )
    if tag == "!AngleAxis" and not (
        _finite_numbers([rotation["angle_deg"]], 1)
        and _finite_numbers(rotation["axis"], 3)
        and any(rotation["axis"])
    ):
        raise bad_value(
            f"{key}.rotation", rotation, "a finite angle_deg and a non-zero axis [x, y, z]"
        )


def _finite_numbers(value, n: int) -> bool:
    return (
        isinstance(value, list)
        and len(value) == n
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        and all(math.isfinite(v) for v in value)
    )


def _set_dotted(schema: type, data: dict, dotted: str, value) -> None:
    parts = dotted.split(".")
    node, node_schema = data, schema
    for depth, part in enumerate(parts):
        fields = _fields(node_schema)
        if part not in fields:
            where = ".".join(parts[:depth]) or "the scenario"
            raise bad_value(
                "--set key",
                dotted,
                f"{part!r} is not a field of {where}; allowed: {', '.join(fields)}",
            )
        if depth == len(parts) - 1:
            node[part] = value
            return
        nested = _nested_schema(fields[part])
        if nested is None:
            raise bad_value("--set key", dotted, f"{part!r} has no sub-fields")
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise bad_value("--set key", dotted, f"{part!r} is not a mapping in the file")
        node_schema = nested


def _plain(value):
    """numpy scalars and arrays as plain Python values (sweeps build cases with numpy)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _first_line(e: Exception) -> str:
    return " ".join(str(e).split())[:300]
