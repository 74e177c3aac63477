# SPDX-License-Identifier: MIT
"""Check a scene against :data:`~fdcoupling.scene.schema.SCHEMA` (types, bounds, unknown keys
with the nearest valid one suggested), fill in its defaults, and render the schema as the
documentation's reference tables."""

from __future__ import annotations

import difflib
import math

from fdcoupling.errors import InputError
from fdcoupling.scene.schema import REQUIRED, SCHEMA, Key, Section

__all__ = ["default", "schema_markdown", "validate"]

_TYPE_TEXT = {"float": "a number", "int": "an integer", "bool": "true or false",
              "str": "a string", "vector": "a list of 2 or 3 numbers",
              "vectors": "a list of points", "ints": "a list of integers",
              "strs": "a list of strings"}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_value(key: Key, value, where: str):
    where = f"key {where!r}"
    kind = key.kind
    ok = {
        "float": _is_number(value),
        "int": isinstance(value, int) and not isinstance(value, bool),
        "bool": isinstance(value, bool),
        "str": isinstance(value, str),
        "vector": isinstance(value, list) and len(value) in (2, 3)
        and all(_is_number(v) for v in value),
        "vectors": isinstance(value, list) and len(value) > 0 and all(
            isinstance(p, list) and len(p) in (2, 3) and all(_is_number(v) for v in p)
            for p in value),
        "ints": isinstance(value, list) and all(isinstance(v, int) and not isinstance(v, bool)
                                                for v in value),
        "strs": isinstance(value, list) and all(isinstance(v, str) for v in value),
    }[kind]
    if not ok:
        raise InputError(f"{where}: must be {_TYPE_TEXT[kind]}, got {value!r}")
    if kind == "float":
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"{where}: must be a finite number, got {value!r}")
    if kind in ("vector", "vectors"):
        points = value if kind == "vectors" else [value]
        for i, point in enumerate(points):
            if not all(math.isfinite(v) for v in point):
                at = f" (point {i})" if kind == "vectors" else ""
                raise InputError(f"{where}{at}: every entry must be a finite number, got "
                                 f"{point!r}")
    for item in (value if kind == "strs" else [value]) if key.choices else ():
        if item not in key.choices:
            near = difflib.get_close_matches(str(item), [str(c) for c in key.choices], 1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            each = "each entry " if kind == "strs" else ""
            raise InputError(f"{where}: {each}must be one of {list(key.choices)}, got "
                             f"{item!r}{hint}")
    if kind in ("float", "int", "ints"):
        unit = f" {key.unit}" if key.unit else ""
        each = "each entry " if kind == "ints" else ""
        for item in value if kind == "ints" else [value]:
            if key.positive and not item > 0:
                raise InputError(f"{where}: {each}must be > 0{unit}, got {value!r}")
            if key.low is not None and item < key.low:
                raise InputError(f"{where}: {each}must be >= {key.low:g}{unit}, got {value!r}")
            if key.above is not None and not item > key.above:
                raise InputError(f"{where}: {each}must be > {key.above:g}{unit}, got {value!r}")
            if key.high is not None and item > key.high:
                raise InputError(f"{where}: {each}must be <= {key.high:g}{unit}, got {value!r}")
    return value


def _at(where: str) -> str:
    return f"[{where}] " if where else ""


def _validate_table(section: Section, table, where: str) -> dict:
    if not isinstance(table, dict):
        raise InputError(f"{_at(where)}must be a table, got {table!r}")
    for name in table:
        if name not in section.keys:
            near = difflib.get_close_matches(name, list(section.keys), 1, cutoff=0.5)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            valid = ", ".join(section.keys)
            raise InputError(f"{_at(where)}unknown key {name!r}{hint} (valid keys: {valid})")
    out = {}
    for name, spec in section.keys.items():
        here = f"{where}.{name}" if where else name
        if isinstance(spec, Section):
            if name in table:
                out[name] = _validate_section(spec, table[name], here)
            elif not spec.optional:
                raise InputError(f"{_at(where)}the section [{here}] is required ({spec.doc})")
            elif spec.array or spec.many:
                out[name] = [] if spec.array else {}
            elif spec.switch or any(k.default is REQUIRED for k in spec.keys.values()
                                    if isinstance(k, Key)):
                out[name] = None  # absent: the scene has no such part (a fluid, a reference)
            else:  # absent: every key at its default
                out[name] = _validate_table(spec, {}, here)
            continue
        if name in table:
            out[name] = _check_value(spec, table[name], here)
        elif spec.default is REQUIRED:
            raise InputError(f"{_at(where)}the key {here!r} is required ({spec.doc}"
                             f"{', ' + spec.unit if spec.unit else ''})")
        else:
            out[name] = spec.default
    return out


def _validate_section(section: Section, value, where: str):
    if section.array:
        items = value if isinstance(value, list) else [value]
        return [_validate_table(section, item, f"{where}[{i}]") for i, item in enumerate(items)]
    if section.many:
        if not isinstance(value, dict):
            raise InputError(f"{_at(where)}must be a table of named tables, got {value!r}")
        return {name: _validate_table(section, item, f"{where}.{name}")
                for name, item in value.items()}
    return _validate_table(section, value, where)


def default(section: str, key: str):
    """The schema's default of ``[section] key`` (for the keys of a layer's API, read from
    that layer: :mod:`fdcoupling.coupling.base`, :mod:`fdcoupling.fluid.options`, the DEM's
    ``Material``, ``Models`` and ``Interactions``)."""
    return SCHEMA.keys[section].keys[key].default


def validate(document: dict, source: str) -> dict:
    """Check a parsed scene against :data:`SCHEMA`; returns it with every default filled.

    Raises:
        InputError: naming ``source``, the key and what it allows.
    """
    try:
        return _validate_table(SCHEMA, document, "")
    except InputError as err:
        raise InputError(f"{source}: {err}") from None


def schema_markdown() -> str:
    """The schema as Markdown tables (one per section), for the documentation."""
    lines = ["Top-level keys:", "", "| key | type | default | unit | meaning |",
             "|---|---|---|---|---|"]

    def row(name: str, key: Key) -> str:
        kind = key.kind + (f" ({' / '.join(map(str, key.choices))})" if key.choices else "")
        default = "*required*" if key.default is REQUIRED else (
            "—" if key.default is None else f"`{key.default!r}`".replace("|", "\\|"))
        return f"| `{name}` | {kind} | {default} | {key.unit} | {key.doc} |"

    def table(section: Section, title: str) -> None:
        subs = []
        lines.extend(["", f"## `{title}`", "", section.doc + ".", "",
                      "| key | type | default | unit | meaning |", "|---|---|---|---|---|"])
        for name, spec in section.keys.items():
            if isinstance(spec, Section):
                subs.append((name, spec))
                kind = "array of tables" if spec.array else "table"
                lines.append(f"| `{name}` | {kind} | — | | {spec.doc} (below) |")
            else:
                lines.append(row(name, spec))
        for name, spec in subs:
            suffix = "[[...]]" if spec.array else ""
            table(spec, f"{title}.{name}{suffix}")

    for name, spec in SCHEMA.keys.items():
        if isinstance(spec, Key):
            lines.append(row(name, spec))
    for name, spec in SCHEMA.keys.items():
        if isinstance(spec, Section):
            head = f"[[{name}]]" if spec.array else (f"[{name}.NAME]" if spec.many else f"[{name}]")
            table(spec, head)
    return "\n".join(lines) + "\n"
