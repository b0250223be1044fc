"""Horizon rollouts: the batched parallel call is the serial kernel, bit for bit, and the
monitor's shortcuts (one rollout for both branches at neutral spools) change no result."""

from __future__ import annotations

import numpy as np
import pytest

from tipover_core.estimate import estimate_hydraulics
from tipover_core.monitor import Monitor
from tipover_core.params import MP
from tipover_core.predict import Predictor, Rollout
from tipover_core.scenarios import load_scenario


@pytest.fixture(scope="module")
def run():
    scen = load_scenario("pick_and_place")
    model = scen.model()
    return scen, model, scen.run(model)


def _jobs(scen, model, res) -> list[Rollout]:
    """Rollouts from states along the run (both phases), with varied commands and payloads."""
    jobs = []
    rng = np.random.default_rng(3)
    for i in range(0, res.t.size, 150):
        mp = model.mp.copy()
        mp[MP.mpay] *= rng.uniform(0.7, 1.3)
        u = tuple(float(x) for x in rng.uniform(-1.0, 1.0, 2))
        jobs.append(Rollout(mp, res.q[i], res.qd[i], res.h[i], int(res.phase[i]), u))
    return jobs


def test_batched_rollouts_equal_the_serial_kernel_bit_for_bit(run):
    scen, model, res = run
    jobs = _jobs(scen, model, res)
    assert {j.phase for j in jobs} == {1, 2}
    pred = Predictor(model.hp)
    serial = [pred.branch(j.mp, j.q, j.qd, j.h, j.phase, j.u) for j in jobs]
    assert pred.rollouts(jobs) == serial
    assert pred.rollouts(jobs[:3]) == serial[:3]  # a smaller call on the grown buffers
    assert pred.rollouts([]) == []


def test_neutral_spools_one_rollout_gives_what_two_give(run):
    """At neutral spools the monitor rolls out once for both branches; the prediction is the
    one of two separate rollouts."""
    model = run[1]
    mon = Monitor(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = mon.config.joint_names
    for k in range(3):
        t = k / mon.config.rate
        mon.on_pitch(t, q[2], 0.0)
        mon.on_valves(t, 0, 0.0)
        mon.on_valves(t, 1, 0.0)
        mon.on_joint_state(t, names, q[3:], (0.0, 0.0), tau)
    plan = mon.plan(0.05)
    assert len(plan.rollouts) == 1 + (plan.band is not None)
    out = mon.finish(plan, mon.predictor.rollouts(plan.rollouts))
    job = plan.rollouts[0]
    both = Predictor(model.hp).predict(job.mp, job.q, job.qd, job.h, job.phase, (0.0, 0.0))
    assert out.predicted_min_margin == min(both.hold.min_margin, both.stop.min_margin)
    assert out.time_to_liftoff == both.worst.time_to_liftoff
    assert out.branch == both.branch


def test_moving_spools_roll_out_both_branches(run):
    _, model, res = run
    pred = Predictor(model.hp)
    i = int(np.searchsorted(res.t, 8.0))
    h = estimate_hydraulics(model.mp, model.hp, res.q[i], 1, None, (-0.4, 1.0), 1e6)
    p = pred.predict(model.mp, res.q[i], res.qd[i], h, 1, (-0.4, 1.0))
    assert p.hold != p.stop  # the extension held goes further than the stop
    assert p.hold.min_margin < p.stop.min_margin
