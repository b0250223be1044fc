"""``tipover info``: what a bag holds, and the summary of its recorded alerts.

Lists the files, time span, and per topic its type, message count, mean rate and offered
QoS; topics that cannot be decoded are flagged with the reason. Every chunk is checked: the
messages of damaged ones are counted as lost beside the recorded count and each damaged chunk
is named. If the bag has
``/tipover/margin``, the recorded levels are summarized against the ground truth in
``/base/state`` (see :mod:`.summary`).
"""

from __future__ import annotations

from pathlib import Path

from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.reader import BagReader
from tipover_predictor.bags.summary import BagSummary, GroundTruth, format_summary, summarize
from tipover_predictor.bags.topics import BASE_TOPIC, MARGIN_TOPIC

_NS = 1e-9


def recorded_summary(reader: BagReader) -> BagSummary | None:
    """Summary of the bag's recorded ``/tipover/margin`` levels, or None without margins.

    Messages that do not decode are counted in ``skipped``.
    """
    if MARGIN_TOPIC not in reader.topics or MARGIN_TOPIC in reader.undecodable:
        return None
    stamps: list[float] = []
    levels: list[int] = []
    truth = GroundTruth()
    skipped = 0
    wanted = [MARGIN_TOPIC] + ([BASE_TOPIC] if BASE_TOPIC not in reader.undecodable else [])
    for m in reader.messages(wanted):
        try:
            msg = reader.decode(m)
        except BagError:
            skipped += 1
            continue
        if m.topic == BASE_TOPIC:
            truth.add(msg)
        else:
            stamps.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
            levels.append(int(msg.level))
    return summarize(stamps, levels, truth, skipped) if stamps else None


def _qos(offers: list[dict]) -> str:
    if not offers:
        return "-"
    o = offers[0]
    return f"{o.get('reliability', '?')}/{o.get('durability', '?')}" + (
        f" (+{len(offers) - 1})" if len(offers) > 1 else ""
    )


def _lost(reader: BagReader) -> str:
    """`` (K of them lost: ...)``, or nothing for an intact bag."""
    if not reader.losses:
        return ""
    k = reader.lost_count
    return f" ({'an unknown number' if k is None else k} of them lost, see the warnings)"


def describe(path: str | Path, summary: bool = True) -> str:
    """The text ``tipover info`` prints.

    Raises:
        BagError: the bag cannot be read.
    """
    with BagReader(path) as r:
        losses = r.check()
        span = (r.end_ns - r.start_ns) * _NS
        size = sum(f.stat().st_size for f in r.files)
        lines = [
            f"bag        {r.path}",
            f"files      {', '.join(f.name for f in r.files)} ({size / 1e6:.2f} MB, "
            f"{r.chunk_count} chunks)",
            f"start      {r.start_ns * _NS:.3f} s   duration {span:.3f} s   "
            f"messages {r.message_count}" + _lost(r),
            "topics",
        ]
        width = max((len(n) for n in r.topics), default=0)
        for name, t in sorted(r.topics.items()):
            rate = f"{t.count / span:7.1f} Hz" if span > 0 else "       - "
            lines.append(
                f"  {name:<{width}}  {t.count:7d}  {rate}  {_qos(t.offered_qos):26s} {t.msgtype}"
            )
        for name, reason in sorted(r.undecodable.items()):
            lines.append(f"warning: {name} cannot be decoded: {reason}")
        lines += [f"warning: {loss}" for loss in losses]
        lines += [f"warning: {note}" for note in r.notes]
        if summary:
            s = recorded_summary(r)
            if s is not None:
                lines += [
                    "recorded alerts (/tipover/margin against /base/state)",
                    *("  " + line for line in format_summary(s).splitlines()),
                ]
    return "\n".join(lines)
