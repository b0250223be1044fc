"""``tipover evaluate --compare``: an offline evaluation against the margins recorded in the bag.

Each ``/tipover/margin`` of the bag (published by the live node, or by the run that made the
bag) is matched by stamp with the offline cycle that answers the same joint state, and the two
messages are compared field by field, exactly (NaN equal to NaN; ``cycle_time``, wall-clock
time, aside). With ``--inputs recorded`` and the same settings every recorded cycle should be
reproduced; with other settings or another model version the comparison says where and how
much the outputs moved.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tipover_core.alerts import AlertLevel
from tipover_predictor import messages
from tipover_predictor.bags.reader import BagReader
from tipover_predictor.bags.topics import MARGIN_TOPIC
from tipover_ros import convert

_IGNORED = ("cycle_time", "__msgtype__")


@dataclass(frozen=True)
class Comparison:
    """How the offline margins compare with the recorded ones.

    Attributes:
        recorded: recorded margins that answer a joint state (not STALE).
        matched: of those, the ones with an offline cycle at the same stamp.
        identical: of those, the ones equal in every field.
        level_differs: of those, the ones with another alert level.
        fields: per field, in how many matched cycles it differs.
        first: stamp [s] and differing fields of the first differing cycle, if any.
        stale: recorded STALE margins, not compared (they carry no prediction, and those of
            the node's timer answer no joint state).
    """

    recorded: int
    matched: int
    identical: int
    level_differs: int
    fields: dict[str, int] = field(default_factory=dict)
    first: tuple[float, tuple[str, ...]] | None = None
    stale: int = 0


def fields_equal(a: Any, b: Any) -> bool:
    """``a`` (rosbags) equals ``b`` (rclpy) exactly, nested messages field by field.

    NaN equals NaN; ``cycle_time`` is set aside.
    """
    if hasattr(a, "__dataclass_fields__"):
        return all(fields_equal(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__
                   if f not in _IGNORED)  # fmt: skip
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def compare_with_recorded(bag: str | Path, cycles: Sequence[Any]) -> Comparison:
    """Compare the offline ``cycles`` (:class:`~.evaluate.Cycle`) with ``bag``'s margins."""
    offline = {}
    for c in cycles:
        msg = messages.stability_margin(c.out, c.time)
        offline.setdefault(convert.stamp_to_ns(msg.header.stamp), msg)
    recorded = matched = identical = level_differs = stale = 0
    counts: Counter[str] = Counter()
    first = None
    with BagReader(bag) as reader:
        stream = reader.messages([MARGIN_TOPIC]) if MARGIN_TOPIC in reader.topics else ()
        for m in stream:
            rec = reader.decode(m)
            if rec.level == AlertLevel.STALE:
                stale += 1
                continue
            recorded += 1
            stamp = convert.stamp_to_ns(rec.header.stamp)
            off = offline.get(stamp)
            if off is None:
                continue
            matched += 1
            bad = tuple(
                f for f in rec.__dataclass_fields__
                if f not in _IGNORED and not fields_equal(getattr(rec, f), getattr(off, f))
            )  # fmt: skip
            if not bad:
                identical += 1
                continue
            counts.update(bad)
            level_differs += "level" in bad
            if first is None:
                first = (stamp * 1e-9, bad)
    return Comparison(recorded, matched, identical, level_differs, dict(counts), first, stale)


def format_comparison(c: Comparison, t0: float) -> str:
    """Human-readable lines; times after ``t0`` [s]."""
    if not c.recorded:
        return f"compared: the bag has no valid {MARGIN_TOPIC} to compare with"
    lines = [
        f"compared with the bag's {MARGIN_TOPIC}: {c.identical} of {c.matched} cycles identical "
        f"bit for bit ({c.recorded - c.matched} recorded without an offline cycle at their "
        f"stamp; {c.stale} STALE margins not compared); alert level differs in "
        f"{c.level_differs}"
    ]
    if c.first is not None:
        t, fields = c.first
        ranked = sorted(c.fields.items(), key=lambda kv: -kv[1])[:5]
        most = ", ".join(f"{name} {n}" for name, n in ranked)
        lines.append(f"first difference at {t - t0:.2f} s ({', '.join(fields[:4])}); "
                     f"cycles differing per field: {most}")  # fmt: skip
    return "\n".join(lines)
