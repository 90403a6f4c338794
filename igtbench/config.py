"""The strict config reader every layer uses: YAML in, a validated frozen model out.

Files are read by a YAML 1.2 core-schema loader that refuses repeated keys, alias bombs, deep
nesting and oversized files (the limits in :mod:`igtbench.limits`), then validated strictly into
a pydantic :class:`StrictModel` (unknown keys refused, values immutable). Every problem becomes a
:class:`ConfigError` whose one-line message names the file and the key path.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from igtbench.limits import MAX_CONFIG_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message is one line, fit for a user."""


class StrictModel(BaseModel):
    """Base for all config models: unknown keys are refused, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# --------------------------------------------------------------------------- loading

M = TypeVar("M", bound=BaseModel)


def validation_message(err: ValidationError, source: str, options: Mapping[str, str] | None = None) -> str:
    """The one line every validation error becomes: ``source: key.path: message; ...``. When the
    first problem is in a field that a command-line option set (``options``: field -> option
    name), the line names that option instead: ``--speed-max: ...``."""
    errors = err.errors()
    first = errors[0]
    field = str(first["loc"][0]) if first["loc"] else ""
    if options and field in options:
        return f"{options[field]}: {first['msg'].removeprefix('Value error, ')}"
    parts = []
    for e in errors:
        loc = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{loc}: {msg}" if loc else msg)
    return f"{source}: " + "; ".join(parts)


def validated(model: type[M], data: dict[str, Any], source: str, options: Mapping[str, str] | None = None) -> M:
    """``model`` from values that are already typed (a parsed config merged with command-line
    options); a bad value is a one-line :class:`ConfigError` (see :func:`validation_message`)."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(validation_message(err, source, options)) from None


class _Refused(yaml.YAMLError):
    """A YAML file over one of the parsing limits; the message names the limit."""


# libyaml's parser where PyYAML has it (4 times the pure-Python one's speed), else the pure-Python one.
_SafeLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _UniqueKeyLoader(_SafeLoader):
    """YAML's safe loader with YAML 1.2's core schema, refusing a mapping that repeats a key (YAML
    keeps the last silently) and, with aliases expanded, more than MAX_YAML_NODES values (an alias
    bomb); the nesting limit is checked on the events first (:func:`_check_depth`).

    Scalars follow the core schema (:func:`_core_schema`), not YAML 1.1's: ``020`` is 20 and
    ``010`` is 10 (not octal), ``1e-3`` and ``.5`` are floats, and ``1_6``, ``0b10000``, ``1:30``,
    ``yes`` and dates are strings. Every key is a string (:func:`_unique_mapping`)."""

    def get_single_node(self) -> Any:
        node = super().get_single_node()
        if node is not None:
            _count_nodes(node, {}, set())
        return node


_CORE_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_CORE_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                         r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")


def _core_schema(cls: Any) -> None:
    """Give a loader YAML 1.2's core-schema tags for plain scalars (null, bool, int, float; all
    else a string), in place of YAML 1.1's."""
    cls.yaml_implicit_resolvers = {}
    cls.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
    cls.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))
    cls.add_implicit_resolver("tag:yaml.org,2002:int", _CORE_INT, list("-+0123456789"))
    cls.add_implicit_resolver("tag:yaml.org,2002:float", _CORE_FLOAT, list("-+0123456789."))


def _core_int(loader: _UniqueKeyLoader, node: yaml.ScalarNode) -> int:
    """A core-schema integer: decimal (leading zeros are decimal), ``0o`` octal or ``0x`` hex."""
    text = str(loader.construct_scalar(node))
    if not _CORE_INT.match(text):
        raise yaml.constructor.ConstructorError(None, None, f"'{text}' is not a YAML 1.2 integer", node.start_mark)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


_core_schema(_UniqueKeyLoader)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _core_int)


def _check_depth(text: str) -> None:
    """Refuse lists and mappings nested deeper than MAX_YAML_DEPTH, from the parser's events,
    before any node is built (building them recurses once per level)."""
    depth = 0
    refused = f"nested more than MAX_YAML_DEPTH = {MAX_YAML_DEPTH} levels"
    try:
        for event in yaml.parse(text, Loader=_SafeLoader):
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_YAML_DEPTH:
                    line = event.start_mark.line + 1 if event.start_mark is not None else "?"
                    raise _Refused(f"{refused} (line {line})")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
    except yaml.MarkedYAMLError as exc:
        if "nesting depth" in str(exc.problem):  # libyaml's own limit (1000), met while scanning ahead
            raise _Refused(refused) from None
        raise


def _count_nodes(node: yaml.Node, sizes: dict[int, int], open_: set[int]) -> int:
    """The number of values under ``node`` with every alias expanded (each shared node counted
    once per reference); over MAX_YAML_NODES it is refused."""
    key = id(node)
    if key in sizes:
        return sizes[key]
    if key in open_:
        raise _Refused("an alias refers to a value that contains it (a recursive alias)")
    open_.add(key)
    n = 1
    if isinstance(node, yaml.SequenceNode):
        n += sum(_count_nodes(child, sizes, open_) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        n += sum(_count_nodes(k, sizes, open_) + _count_nodes(v, sizes, open_) for k, v in node.value)
    open_.discard(key)
    if n > MAX_YAML_NODES:
        raise _Refused(f"more than MAX_YAML_NODES = {MAX_YAML_NODES} values with its aliases expanded (an alias bomb?)")
    sizes[key] = n
    return n


def _key_text(key: Any) -> str:
    """A mapping key as the string it becomes (JSON's form for a number, a boolean or null)."""
    return key if isinstance(key, str) else json.dumps(key)


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    """A mapping whose keys are strings, unique after conversion: ``1`` and ``'1'`` (or ``true``
    and ``'true'``) are one key given twice, and a list or mapping is no key at all."""
    out: dict[str, Any] = {}
    loader.flatten_mapping(node)
    for key_node, value_node in node.value:
        if not isinstance(key_node, yaml.ScalarNode):
            kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
            raise yaml.constructor.ConstructorError(None, None, f"a {kind} used as a key (keys are names)",
                                                    key_node.start_mark)
        key = _key_text(loader.construct_object(key_node, deep=deep))
        if key in out:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


class _Dumper(yaml.SafeDumper):
    """YAML's safe dumper, quoting a string that :func:`read_yaml` would read as a number
    (``"1e5"``), so that what it writes reads back the same."""


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
# The dumper quotes what either schema reads as a number: YAML 1.1's forms, then YAML 1.2's.
_Dumper.add_implicit_resolver("tag:yaml.org,2002:int", _CORE_INT, list("-+0123456789"))
_Dumper.add_implicit_resolver("tag:yaml.org,2002:float", _CORE_FLOAT, list("-+0123456789."))


def dump_yaml(data: Any, flow_leaves: bool = False) -> str:
    """``data`` as YAML (keys in their order) that :func:`read_yaml` reads back as ``data``;
    ``flow_leaves`` writes lists of plain values on one line (``[0.1, 0.2, 0.3]``)."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None if flow_leaves else False)


def read_yaml(path: Path | str) -> Any:
    """Read a YAML file, turning a missing, unreadable, non-UTF-8 or oversized file, a syntax
    error and a repeated key into :class:`ConfigError`."""
    p = Path(path)
    try:
        if not p.is_file():
            raise ConfigError(f"{p}: file not found")
        if p.stat().st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{p}: {p.stat().st_size} bytes, larger than MAX_CONFIG_BYTES = {MAX_CONFIG_BYTES}; "
                              "not a config file")
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror or exc})") from None
    try:
        _check_depth(text)
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
    except _Refused as exc:
        raise ConfigError(f"{p}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None)
        detail = f": {problem}" if problem and ("duplicate key" in problem or "as a key" in problem
                                               or "YAML 1.2" in problem) else ""
        raise ConfigError(f"{p}: not valid YAML{where}{detail}") from None


def _json_text(data: Any, where: str = "") -> Any:
    """``data`` as JSON text; YAML values JSON has no form for (dates, sets) are refused."""
    try:
        return json.dumps(data, allow_nan=True)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: holds a value that is not a plain number, string, list or mapping ({exc})") from None


def parse_model(model: type[M], data: Any, source: str) -> M:
    """Validate ``data`` as ``model``, strictly: a string or a boolean is never taken for a number
    (``N: "16"``, ``start_q: [true, 0, 0]``), as in JSON; errors name ``source`` and the key path."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    try:
        return model.model_validate_json(_json_text(data, source), strict=True)
    except ValidationError as err:
        raise ConfigError(validation_message(err, source)) from None


def read_config(path: Path | str, _depth: int = 0) -> Any:
    """Read a config file; a top-level ``extends: other.yaml`` (relative to the file) starts from
    that file's mapping and replaces its top-level keys by the ones given here."""
    data = read_yaml(path)
    if not isinstance(data, dict) or "extends" not in data:
        return data
    base_name = data.pop("extends")
    if not isinstance(base_name, str):
        raise ConfigError(f"{path}: extends: expected a file name")
    if _depth >= 8:
        raise ConfigError(f"{path}: extends: more than 8 levels (a cycle?)")
    base = read_config(Path(path).parent / base_name, _depth + 1)
    if not isinstance(base, dict):
        raise ConfigError(f"{path}: extends: {base_name} does not hold a mapping")
    return base | data


def config_digest(path: Path | str) -> str:
    """sha256 of a config file's resolved content (``extends`` followed, keys sorted): a resumed
    run checks it, so a robot or scenario edited between an interrupted run and its resume is
    noticed whatever its path."""
    import hashlib

    text = json.dumps(read_config(path), sort_keys=True, allow_nan=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def load_model(model: type[M], path: Path | str) -> M:
    """``model`` from the config file at ``path`` (``extends`` followed), strictly validated."""
    return parse_model(model, read_config(path), str(path))
