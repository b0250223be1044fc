"""Over DDS: the simulator stands on its scenario's machine; two machines share one domain.

The simulator's static deflection (edge heights on ``base/state`` against the springs'
natural length) is compared with the model's static equilibrium of the scenario's machine.
Two simulator + predictor pairs in the namespaces ``/loader1`` and ``/loader2`` must not hear
each other: each predictor's margins carry its own machine's stamps and pitch, and every
publisher and subscription of a namespaced topic belongs to that namespace's nodes.
"""

from __future__ import annotations

import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

READY_TIMEOUT_S = 90.0  # first valid margins of two predictors (numba cache cold: compiles)
HEIGHT_TOL_M = 1e-4  # the machine at rest sits at the equilibrium to well below this
NAMESPACES = {"/loader1": 5000.0, "/loader2": 500.0}  # namespace: payload [kg], at rest


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _at_rest(model: LogLoaderModel, q4: float, q5: float) -> tuple[float, float]:
    """Rear and front edge heights [m] of the base settled under the pose (q4, q5)."""
    return model.edge_heights(model.static_equilibrium(q4, q5), 1)


@pytest.mark.parametrize("name", ["soft_ground", "backward_tip"])
def test_the_simulator_stands_on_its_scenarios_machine(launch, probe, name):
    from tipover_msgs_sim.msg import BaseState
    from tipover_ros import qos

    sc = load_scenario(name)
    expected = _at_rest(sc.model(), sc.q4, sc.q5)
    bundled = LogLoaderModel(payload_mass=sc.model().params.payload_mass)
    dropped = _at_rest(bundled, sc.q4, sc.q5)  # what a simulator dropping `machine:` stands on
    assert max(abs(a - b) for a, b in zip(expected, dropped, strict=True)) > 100 * HEIGHT_TOL_M
    bases = probe.record(BaseState, "/base/state", qos.STATE)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=name)
    assert probe.spin_until(lambda: len(bases) >= 20, 60.0), launch.logs()
    base = bases[-1][1]
    got = (base.rear_edge_height, base.front_edge_height)
    x0 = sc.model().params.suspension.natural_length
    print(
        f"\n{name}: deflection rear {x0 - got[0]:.4f} m, front {x0 - got[1]:.4f} m "
        f"(scenario's machine {x0 - expected[0]:.4f}, {x0 - expected[1]:.4f} m; "
        f"bundled {x0 - dropped[0]:.4f}, {x0 - dropped[1]:.4f} m)"
    )
    assert got == pytest.approx(expected, abs=HEIGHT_TOL_M)


def test_two_machines_in_two_namespaces_do_not_hear_each_other(launch, probe):
    from tipover_msgs_sim.msg import BaseState, StabilityMargin
    from tipover_ros import qos

    rec = {}
    for ns, payload in NAMESPACES.items():
        rec[ns] = {
            "margin": probe.record(StabilityMargin, f"{ns}/tipover/margin", qos.MARGIN_ANY),
            "base": probe.record(BaseState, f"{ns}/base/state", qos.STATE),
        }
        remap = ("--ros-args", "-r", f"__ns:={ns}")
        launch.start(
            f"simulator_{ns[1:]}", "tipover_sim.simulator_node", *remap,
            scenario="pick_and_place", payload_kg=payload,
        )  # fmt: skip
        launch.start(f"predictor_{ns[1:]}", "tipover_predictor.predictor_node", *remap)
    root = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)

    def valid(ns: str) -> list:
        return [m for _, m in rec[ns]["margin"] if m.level != AlertLevel.STALE]

    assert probe.spin_until(
        lambda: all(len(valid(ns)) >= 25 for ns in NAMESPACES), READY_TIMEOUT_S
    ), launch.logs()
    probe.spin_for(0.2)
    pitches = {}
    for ns in NAMESPACES:
        own_stamps = {_stamp_ns(b) for _, b in rec[ns]["base"]}
        other = next(o for o in NAMESPACES if o != ns)
        other_stamps = {_stamp_ns(b) for _, b in rec[other]["base"]}
        assert not own_stamps & other_stamps  # else the stamps could not tell them apart
        first = min(own_stamps)  # the probe may have matched later than the predictor
        margins = [m for m in valid(ns) if _stamp_ns(m) >= first]
        # valid margins answer states of their own machine, never the other's (a state lost
        # to the probe under a stall of the loaded machine leaves a margin unmatched)
        own = sum(_stamp_ns(m) in own_stamps for m in margins)
        assert own >= 0.9 * len(margins) > 0, f"{ns}: {own} of {len(margins)} matched"
        assert not any(_stamp_ns(m) in other_stamps for m in margins), ns
        base_pitch = rec[ns]["base"][-1][1].pitch
        assert margins[-1].pitch == pytest.approx(base_pitch, abs=1e-6), ns
        pitches[ns] = base_pitch
    print(f"\nbase pitch at rest: {pitches} rad")
    assert abs(pitches["/loader1"] - pitches["/loader2"]) > 1e-3  # the payloads tell them apart
    assert not root, "a margin on the root namespace's /tipover/margin"

    graph = probe.node
    for ns in NAMESPACES:
        for topic in ("joint_states", "base/imu", "base/state", "valves/boom", "tipover/margin"):
            name = f"{ns}/{topic}"
            peers = [
                i
                for i in graph.get_publishers_info_by_topic(name)
                + graph.get_subscriptions_info_by_topic(name)
                if i.node_name != probe.node.get_name()
            ]
            assert peers, name
            assert {i.node_namespace for i in peers} == {ns}, name
        joint_subs = graph.get_subscriptions_info_by_topic(f"{ns}/joint_states")
        assert [i.node_name for i in joint_subs] == ["tipover_predictor"], ns
        valve_subs = graph.get_subscriptions_info_by_topic(f"{ns}/valves/boom")
        assert sorted(i.node_name for i in valve_subs) == ["tipover_predictor", "tipover_simulator"]
    for topic in ("/joint_states", "/base/imu", "/valves/boom", "/valves/stick"):
        assert graph.count_publishers(topic) == 0 and graph.count_subscribers(topic) == 0, topic
    # /diagnostics stays absolute: both predictors publish on the one topic
    diag = graph.get_publishers_info_by_topic("/diagnostics")
    assert {i.node_namespace for i in diag} == set(NAMESPACES)
