"""A small TOML writer for scenario data (the standard library reads TOML, it does not write it).

Scenario data is nested tables of strings, booleans, numbers (NaN and the
infinities included), local dates and times, and arrays of them, plus arrays of tables (``[[paper]]``, ``[[motion.segments]]``). The
writer puts the scalars and plain arrays of a table first (arrays inline, as
the built-in scenarios are written), then its sub-tables, then its arrays of
tables; :func:`tomllib.loads` of the text gives the data back exactly
(tests/app/test_app_tomlwrite.py).
"""

from __future__ import annotations

import datetime as dt
import json
import math
import re

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _string(text: str) -> str:
    """A TOML basic string: JSON's escapes (\\", \\\\, \\n, \\uXXXX) are TOML's too; TOML also bars DEL."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def dumps_value(v) -> str:
    """An inline TOML value: string, boolean, integer, float, date or time, array or inline table of them."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (dt.datetime, dt.date, dt.time)):
        return v.isoformat()  # TOML's date-times, local dates and local times are ISO 8601
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(dumps_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {dumps_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write a {type(v).__name__} to TOML: {v!r}")


def _is_table_array(v) -> bool:
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _table(data: dict, path: list[str], header: str | None, lines: list[str]) -> None:
    if header is not None:
        lines.append("")
        lines.append(header)
    for k, v in data.items():
        if v is None:
            raise TypeError(f"TOML has no null: {'.'.join(path + [k])} is None")
        if not isinstance(v, dict) and not _is_table_array(v):
            lines.append(f"{_key(k)} = {dumps_value(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            name = ".".join(_key(p) for p in path + [k])
            _table(v, path + [k], f"[{name}]", lines)
    for k, v in data.items():
        if _is_table_array(v):
            name = ".".join(_key(p) for p in path + [k])
            for item in v:
                _table(item, path + [k], f"[[{name}]]", lines)


def dumps(data: dict) -> str:
    """TOML text of ``data`` (nested dicts, lists, str, bool, int, float, dates and times; no None)."""
    lines: list[str] = []
    _table(data, [], None, lines)
    return "\n".join(lines).lstrip("\n") + "\n"
