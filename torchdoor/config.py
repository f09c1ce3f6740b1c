"""Strict, typed configuration: YAML files -> frozen dataclasses, with errors that say what to fix.

Every config in torchdoor is a tree of dataclasses. :func:`from_mapping` builds one from a plain
mapping (parsed YAML) and rejects unknown keys, wrong types and out-of-range values with a
:class:`ConfigError` that names the file, the dotted key and what is allowed. Range checks live in
each dataclass's ``__post_init__`` (raise :class:`ValueError`; the loader adds file and key).
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is wrong. The message names the file, the key and what is allowed."""

    def __init__(self, message: str, *, source: str | Path | None = None, key: str = "") -> None:
        self.source = str(source) if source is not None else None
        self.key = key
        self.detail = message  # what is wrong, without file and key
        where = self.source or "<config>"
        if key:
            where += f": {key}"
        super().__init__(f"{where}: {message}")


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _convert(value: Any, tp: Any, key: str, source: str | None) -> Any:
    """Convert a parsed YAML ``value`` to type ``tp`` or raise :class:`ConfigError`."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        non_none = [a for a in args if a is not type(None)]
        if len(non_none) == 1:  # Optional[X]: X's own error names the nested key and the reason
            return _convert(value, non_none[0], key, source)
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, key, source)
            except ConfigError:
                continue
        raise ConfigError(
            f"expected {' or '.join(_type_name(a) for a in args)}, got {value!r}",
            source=source,
            key=key,
        )
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(
                f"must be one of {', '.join(repr(a) for a in args)}, got {value!r}",
                source=source,
                key=key,
            )
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(
                f"expected a mapping (section), got {value!r}", source=source, key=key
            )
        return from_mapping(tp, value, source=source, prefix=key)
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"expected a list, got {value!r}", source=source, key=key)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(
                    f"expected a list of {len(args)} values, got {len(value)}",
                    source=source,
                    key=key,
                )
            items = [
                _convert(v, a, f"{key}[{i}]", source)
                for i, (v, a) in enumerate(zip(value, args, strict=True))
            ]
        else:
            inner = args[0] if args else Any
            items = [_convert(v, inner, f"{key}[{i}]", source) for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"expected true or false, got {value!r}", source=source, key=key)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"expected an integer, got {value!r}", source=source, key=key)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"expected a number, got {value!r}", source=source, key=key)
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ConfigError(f"expected a finite number, got {value!r}", source=source, key=key)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"expected a string, got {value!r}", source=source, key=key)
        return value
    raise ConfigError(f"unsupported field type {tp!r}", source=source, key=key)


def from_mapping(
    cls: type[T], data: Mapping[str, Any], *, source: str | Path | None = None, prefix: str = ""
) -> T:
    """Build dataclass ``cls`` from ``data``; missing keys take the dataclass defaults.

    Raises:
        ConfigError: unknown key (with the closest valid name), wrong type, or a value that the
            dataclass's ``__post_init__`` rejects.
    """
    src = str(source) if source is not None else None
    if not isinstance(data, Mapping):
        raise ConfigError(f"expected a mapping, got {data!r}", source=src, key=prefix)
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        key = f"{prefix}.{name}" if prefix else str(name)
        if name not in fields:
            close = difflib.get_close_matches(str(name), list(fields), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ConfigError(
                f"unknown key{hint}; allowed: {', '.join(sorted(fields))}", source=src, key=key
            )
        kwargs[name] = _convert(value, hints[name], key, src)
    missing = [
        n
        for n, f in fields.items()
        if n not in kwargs
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        dotted = [f"{prefix}.{n}" if prefix else n for n in missing]
        raise ConfigError(
            f"missing required key(s): {', '.join(dotted)}", source=src, key=prefix or ""
        )
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except FieldError as exc:
        key = f"{prefix}.{exc.field}" if prefix else exc.field
        raise ConfigError(exc.message, source=src, key=key) from None
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc), source=src, key=prefix) from None


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: the problem and where (PyYAML's own text spans several lines)."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or (str(exc).strip().splitlines() or ["?"])[0]
    return f"{problem}{where}"


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from ``path`` with clear errors for missing or malformed files."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("file not found", source=p)
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"not valid YAML: {_yaml_problem(exc)}", source=p) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError("the file must hold a mapping of keys to values", source=p)
    return data


def to_dict(obj: Any) -> Any:
    """Plain-Python (YAML/JSON-ready) form of a config dataclass tree."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


def apply_overrides(data: dict[str, Any], overrides: list[str], *, source: str = "--set") -> None:
    """Apply ``key.sub=value`` overrides (values parsed as YAML) to a nested mapping in place."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"expected KEY=VALUE, got {item!r}", source=source)
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"value is not valid YAML: {_yaml_problem(exc)}", source=source, key=key
            ) from None
        node = data
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError("is not a section", source=source, key=part)
            node = child
        node[parts[-1]] = value


class FieldError(ValueError):
    """Raised by a dataclass's ``__post_init__`` for one bad field; the loader adds file and key."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


def require(condition: bool, field: str, message: str) -> None:
    """Raise :class:`FieldError` for ``field`` unless ``condition`` holds (``__post_init__``)."""
    if not condition:
        raise FieldError(field, message)
