"""YAML reading for the project: PyYAML's safe loader, on libyaml's C parser when present.

The pure-Python parser spent about 0.15 s per bag evaluation and 0.08 s per machine model on
the bundled parameter files; the C parser reads them some ten times faster. Both build the
same Python values (the resolver and constructor are the same safe ones), and errors are
``yaml.YAMLError`` either way.
"""

from __future__ import annotations

from typing import Any

import yaml

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def safe_load(text: str) -> Any:
    """Parse one YAML document with the safe loader (plain data only)."""
    return yaml.load(text, Loader=_LOADER)


def describe(err: yaml.YAMLError) -> str:
    """What a parse error says, and where, in one line (its repr holds parser objects)."""
    mark = getattr(err, "problem_mark", None)
    line = f" at line {mark.line + 1}" if mark is not None else ""
    return f"{getattr(err, 'problem', None) or type(err).__name__}{line}"
