"""The monitor's parameter hypotheses: which rollouts they add, with which parameters.

Besides the nominal machine, the monitor rolls forward a heavier and a lighter payload (the
estimate ± 2σ, or ± a band around a given payload) and a softer suspension, one hypothesis per
``band_every`` cycles in turn (:data:`BAND`, :func:`band_turn`), so their cost is spread over
the cycles. :class:`Hypotheses` keeps the latest result of each; the published spreads are
taken over them, and the alerts use the pessimistic side.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tipover_core.params import MP
from tipover_core.predict import BRANCH_HOLD, BRANCH_STOP, BranchResult, pessimistic, spread

BAND = (("heavy", BRANCH_HOLD), ("heavy", BRANCH_STOP), ("soft", BRANCH_HOLD),
        ("light", BRANCH_HOLD))  # fmt: skip
"""The hypothesis rollouts (hypothesis, branch), in the order they take turns."""


def band_turn(now: float, rate: float, band_every: int) -> tuple[str, int] | None:
    """The hypothesis rolled out in the cycle at ``now`` [s], if it is one's turn.

    One every ``band_every`` cycles, in turn; the turn follows the cycle's place on the stamp
    grid of ``rate`` [Hz], so a replay refreshes the same ones.
    """
    k = round(now * rate)
    if k % band_every != 0:
        return None
    return BAND[(k // band_every) % len(BAND)]


def hypothesis_parameters(nominal: np.ndarray, mass: float, half: float,
                          suspension_band: float) -> dict[str, np.ndarray]:  # fmt: skip
    """The packed parameters (``MP`` layout) of the nominal model and of each hypothesis.

    Args:
        nominal: the machine's packed parameters.
        mass: payload in use [kg].
        half: half-width of the payload hypotheses [kg].
        suspension_band: relative stiffness and damping drop of the soft hypothesis [1].
    """
    nominal = nominal.copy()
    nominal[MP.mpay] = mass
    heavy, light, soft = nominal.copy(), nominal.copy(), nominal.copy()
    heavy[MP.mpay] = mass + half
    light[MP.mpay] = max(0.0, mass - half)
    for k in (MP.k1, MP.k2, MP.b1, MP.b2):
        soft[k] *= 1.0 - suspension_band
    return {"nominal": nominal, "heavy": heavy, "light": light, "soft": soft}


@dataclass
class Hypotheses:
    """The latest result of each hypothesis rollout (by ``BAND`` entry)."""

    results: dict[tuple[str, int], BranchResult] = field(default_factory=dict)

    def worst(self, *nominal: BranchResult) -> BranchResult:
        """The pessimistic result over ``nominal`` and every hypothesis."""
        return pessimistic([*nominal, *self.results.values()])

    def spreads(self, nominal: dict[int, BranchResult]) -> tuple[float, float]:
        """How far the hypotheses move the scores from the nominal run of their branch.

        Args:
            nominal: the nominal result per branch (``BRANCH_HOLD``, ``BRANCH_STOP``).

        Returns:
            the largest change of the minimum margin [1] and of the time to lift-off [s]
            (0 before any hypothesis ran).
        """
        margin = max((abs(r.min_margin - nominal[b].min_margin)
                      for (_, b), r in self.results.items()), default=0.0)  # fmt: skip
        lift = max((abs(spread([r.time_to_liftoff, nominal[b].time_to_liftoff]))
                    for (_, b), r in self.results.items()), default=0.0)  # fmt: skip
        return margin, lift
