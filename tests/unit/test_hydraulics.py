"""Tests of tipover_core.hydraulics and tipover_core.cylinder_geometry.

The dynamic tests couple one joint to a rigid test rig: a load of inertia ``I`` about the joint
with a gravity torque ``-T·cos(absolute link angle)``, the other joint held still. Figures from
the issue: the boom with the 5-t payload at ~7 m reach (I = 3e5 kg·m², T = 3.5e5 N·m), the stick
with the payload (I = 4e4 kg·m², T = 8.8e4 N·m = 5 t at 1.8 m).
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from tipover_core.cylinder_geometry import cosine_law_constants, length_and_arm
from tipover_core.errors import ModelError, StateError
from tipover_core.hydraulics import (
    NH,
    HydraulicParams,
    cylinder_state,
    function_speeds,
    holding_pressures,
    hydraulic_power,
    hydraulics_rhs,
    joint_torques,
)

PARAMS = HydraulicParams.default()
HP = PARAMS.to_array()
CYLINDERS = (PARAMS.boom, PARAMS.stick)

STICK_FIXED_BOOM = 0.3  # boom angle while the stick rig runs [rad]
BOOM_FIXED_STICK = -1.5  # stick angle while the boom rig runs [rad]

DRIFT_BOUND = 1e-4
"""Documented bound on the leakage drift of a neutral spool holding the rig's load [rad/s]."""


def with_cylinders(params: HydraulicParams, **changes: float) -> HydraulicParams:
    """Copy of ``params`` with the same change applied to both functions."""
    return dataclasses.replace(
        params,
        boom=dataclasses.replace(params.boom, **changes),
        stick=dataclasses.replace(params.stick, **changes),
    )


@dataclass(frozen=True, eq=False)
class Rig:
    """One joint (0 boom, 1 stick) driving a rigid load; state y = [q, q̇, h (6)]."""

    j: int
    inertia: float  # [kg·m²]
    load: float  # gravity torque amplitude T [N·m]
    hp: np.ndarray = field(default_factory=lambda: HP)

    def joints(self, q: float, qd: float) -> tuple[float, float, float, float]:
        """(q4, q5, q̇4, q̇5) with the other joint held still."""
        if self.j == 0:
            return q, BOOM_FIXED_STICK, qd, 0.0
        return STICK_FIXED_BOOM, q, 0.0, qd

    def gravity_torque(self, q: float) -> float:
        """Load torque on the joint [N·m]; the stick's absolute angle includes the boom's."""
        return -self.load * math.cos(q + (STICK_FIXED_BOOM if self.j == 1 else 0.0))

    def rest_state(self, q0: float) -> np.ndarray:
        """At rest at ``q0`` with the cylinders holding the load."""
        tau = [0.0, 0.0]
        tau[self.j] = -self.gravity_torque(q0)
        q4, q5, _, _ = self.joints(q0, 0.0)
        return np.concatenate([[q0, 0.0], holding_pressures(self.hp, q4, q5, *tau)])

    def deriv(self, y: np.ndarray, u_j: float) -> tuple[np.ndarray, float]:
        """(ẏ, actuator torque) for the command ``u_j`` on the rig's joint."""
        u = np.zeros(2)
        u[self.j] = u_j
        hdot = np.empty(NH)
        taus = hydraulics_rhs(self.hp, y[2:], u, *self.joints(y[0], y[1]), hdot)
        tau = taus[self.j]
        qdd = (tau + self.gravity_torque(y[0])) / self.inertia
        return np.concatenate([[y[1], qdd], hdot]), tau


Schedule = Sequence[tuple[float, float]]
"""Piecewise-constant command: (start time [s], u) pairs, in order."""


def command(schedule: Schedule, t: float) -> float:
    u = schedule[0][1]
    for t_start, value in schedule:
        if t >= t_start:
            u = value
    return u


def rk4(rig: Rig, y0: np.ndarray, schedule: Schedule, t_end: float, dt: float) -> np.ndarray:
    """Classical RK4, the lead's fixed-step scheme; rows of y at t = 0, dt, ..., t_end."""
    n = round(t_end / dt)
    out = np.empty((n + 1, y0.size))
    out[0] = y = y0
    for i in range(n):
        u = command(schedule, i * dt)  # breakpoints fall on step boundaries
        k1 = rig.deriv(y, u)[0]
        k2 = rig.deriv(y + 0.5 * dt * k1, u)[0]
        k3 = rig.deriv(y + 0.5 * dt * k2, u)[0]
        k4 = rig.deriv(y + dt * k3, u)[0]
        out[i + 1] = y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return out


def reference(rig: Rig, y0: np.ndarray, schedule: Schedule, t_eval: np.ndarray) -> np.ndarray:
    """Tight implicit solution (Radau), restarted at each command change."""
    bounds = [t for t, _ in schedule if 0.0 < t < t_eval[-1]] + [t_eval[-1]]
    atol = np.r_[1e-10, 1e-10, 1e-10, 1e-2, 1e-2, 1e-10, 1e-2, 1e-2]
    out = np.empty((t_eval.size, y0.size))
    y, t0 = y0, 0.0
    for t1 in bounds:
        u = command(schedule, t0)
        sol = solve_ivp(lambda _t, yy, u=u: rig.deriv(yy, u)[0], (t0, t1), y, method="Radau",
                        rtol=1e-10, atol=atol, dense_output=True)  # fmt: skip
        assert sol.success, sol.message
        inside = (t_eval >= t0) & (t_eval <= t1)
        out[inside] = sol.sol(t_eval[inside]).T
        y, t0 = sol.y[:, -1], t1
    return out


BOOM_RIG = Rig(0, 3e5, 3.5e5)
STICK_RIG = Rig(1, 4e4, 8.8e4)


# ------------------------------------------------------------------------------- geometry


def vector_form(base_pin, rod_pin, q):
    """Length and dL/dq from the pin vectors, independent of the law of cosines."""
    c, s = math.cos(q), math.sin(q)
    r = np.array([c * rod_pin[0] - s * rod_pin[1], s * rod_pin[0] + c * rod_pin[1]])
    d = r - np.asarray(base_pin)
    length = float(np.linalg.norm(d))
    dr_dq = np.array([-r[1], r[0]])
    return length, float(d @ dr_dq) / length


@pytest.mark.parametrize("j", [0, 1])
def test_geometry_matches_vector_form_and_finite_differences(j):
    cyl = CYLINDERS[j]
    for q in np.linspace(*cyl.joint_range, 41):
        length, arm = cylinder_state(HP, j, q)
        ref_length, ref_arm = vector_form(cyl.base_pin, cyl.rod_pin, q)
        assert length == pytest.approx(ref_length, rel=1e-12)
        assert arm == pytest.approx(ref_arm, rel=1e-10)
        eps = 1e-6
        fd = (cylinder_state(HP, j, q + eps)[0] - cylinder_state(HP, j, q - eps)[0]) / (2 * eps)
        assert arm == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize("j", [0, 1])
def test_stroke_covers_the_joint_range_with_a_sound_moment_arm(j):
    cyl = CYLINDERS[j]
    q = np.linspace(*cyl.joint_range, 401)
    length, arm = np.array([cylinder_state(HP, j, qi) for qi in q]).T
    s = length - cyl.retracted_length
    assert np.all(np.diff(length) * np.sign(arm[0]) > 0)  # monotonic
    assert np.all(np.abs(arm) >= 0.2)
    assert 0.0 <= s.min() and s.max() <= cyl.stroke
    assert 1.2 <= s.max() - s.min() <= 1.6  # realistic stroke used by the joint range
    assert cyl.retracted_length > cyl.stroke
    # positive command moves the joint positively: boom cylinders extend, the stick's retracts
    assert np.all(arm > 0) if j == 0 else np.all(arm < 0)


def test_cosine_law_constants_by_hand():
    sum_sq, two_prod, theta0 = cosine_law_constants((1.0, 0.0), (0.0, 2.0))
    assert (sum_sq, two_prod, theta0) == pytest.approx((5.0, 4.0, math.pi / 2))
    length, arm = length_and_arm(sum_sq, two_prod, theta0, 0.0)  # right angle at the joint
    assert length == pytest.approx(math.sqrt(5.0))
    assert arm == pytest.approx(2.0 / math.sqrt(5.0))  # = 1·2·sin 90° / L


# ------------------------------------------------------------------------------- parameters


def test_yaml_units_are_converted_once():
    boom = PARAMS.boom
    assert boom.bore == pytest.approx(0.120)
    assert boom.cap_area == pytest.approx(2 * math.pi / 4 * 0.120**2)
    assert boom.rod_area == pytest.approx(2 * math.pi / 4 * (0.120**2 - 0.085**2))
    assert PARAMS.supply_pressure == pytest.approx(280e5)
    assert boom.relief_gain == pytest.approx(400e-3 / 60 / 30e5)
    assert PARAMS.stick.extension_sign == -1.0 and boom.extension_sign == 1.0


def test_bad_parameters_are_rejected():
    text = resources.files("tipover_core.data").joinpath("hydraulics.yaml").read_text()
    section = yaml.safe_load(text)["hydraulics"]
    del section["boom"]["bore_mm"]
    with pytest.raises(ModelError, match="bore_mm"):
        HydraulicParams.from_dict(section)
    with pytest.raises(ModelError, match="outside"):
        dataclasses.replace(PARAMS.boom, stroke=1.0)  # the joint range needs 1.49 m
    with pytest.raises(ModelError, match="rod diameter"):
        dataclasses.replace(PARAMS.stick, rod=0.15)


# ------------------------------------------------------------------------------- pressures


def test_blocked_cylinder_holds_its_pressure_exactly():
    hp = with_cylinders(PARAMS, leakage=0.0).to_array()
    h0 = np.array([0.0, 150e5, 60e5, 0.0, 200e5, 40e5])
    hdot = np.empty(NH)
    h = h0.copy()
    for _ in range(10_000):  # 10 s of explicit Euler at 1 ms: any nonzero rate would show
        hydraulics_rhs(hp, h, np.zeros(2), 0.2, -1.2, 0.0, 0.0, hdot)
        h = h + 1e-3 * hdot
    assert np.array_equal(h, h0)


@pytest.mark.parametrize("j", [0, 1])
def test_imposed_motion_changes_pressure_per_bulk_modulus(j):
    hp = with_cylinders(PARAMS, leakage=0.0).to_array()
    cyl = CYLINDERS[j]
    q, qd = (0.3, 0.2) if j == 0 else (-1.4, -0.3)
    pa, pb = 180e5, 70e5
    h = np.zeros(NH)
    h[3 * j + 1], h[3 * j + 2] = pa, pb
    h[3 * (1 - j) + 1] = h[3 * (1 - j) + 2] = 50e5
    joints = [0.0, -1.5, 0.0, 0.0]
    joints[j], joints[2 + j] = q, qd
    hdot = np.empty(NH)
    hydraulics_rhs(hp, h, np.zeros(2), *joints, hdot)
    length, arm = vector_form(cyl.base_pin, cyl.rod_pin, q)
    s, sd = length - cyl.retracted_length, arm * qd
    v_a = cyl.dead_volume_cap + cyl.cap_area * s
    v_b = cyl.dead_volume_rod + cyl.rod_area * (cyl.stroke - s)

    def beta_eff(p):
        return PARAMS.bulk_modulus * (
            1 - math.exp(-(p - PARAMS.cavitation_pressure) / PARAMS.air_pressure_scale)
        )

    assert hdot[3 * j + 1] == pytest.approx(-beta_eff(pa) / v_a * cyl.cap_area * sd, rel=1e-9)
    assert hdot[3 * j + 2] == pytest.approx(beta_eff(pb) / v_b * cyl.rod_area * sd, rel=1e-9)
    assert hdot[3 * (1 - j) + 1] == 0.0 and hdot[3 * (1 - j) + 2] == 0.0


def test_holding_pressures_hold_the_torques():
    q4, q5, tau4, tau5 = 0.2, -1.3, 3.2e5, -4.0e4
    h = holding_pressures(HP, q4, q5, tau4, tau5)
    assert h[0] == 0.0 and h[3] == 0.0
    assert joint_torques(HP, h, q4, q5, 0.0, 0.0) == pytest.approx((tau4, tau5), rel=1e-12)
    hdot = np.empty(NH)
    assert hydraulics_rhs(HP, h, np.zeros(2), q4, q5, 0.0, 0.0, hdot) == pytest.approx(
        (tau4, tau5), rel=1e-12
    )
    # the unloaded chamber sits at the documented back-pressure
    assert h[2] == PARAMS.holding_back_pressure  # boom pushes: rod side unloaded
    assert h[5] == PARAMS.holding_back_pressure  # stick torque < 0 with dL/dq5 < 0: pushes
    with pytest.raises(StateError):
        holding_pressures(HP, q4, q5, 2e6, 0.0)  # beyond relief


def test_relief_valve_caps_the_pressure_when_a_falling_boom_is_stopped():
    """Full spool down, then centre: the cap side decelerates the load through the relief."""
    schedule = [(0.0, -1.0), (1.5, 0.0)]
    peak = {}
    for label, relief in (("relief", PARAMS.boom.relief_pressure), ("none", 1e9)):
        params = dataclasses.replace(
            PARAMS, boom=dataclasses.replace(PARAMS.boom, relief_pressure=relief)
        )
        rig = dataclasses.replace(BOOM_RIG, hp=params.to_array())
        y = rk4(rig, rig.rest_state(0.8), schedule, 3.0, 1e-3)
        peak[label] = y[:, 3].max()
        if label == "relief":
            arm = np.array([cylinder_state(HP, 0, q)[1] for q in y[:, 0]])
            displaced = PARAMS.boom.cap_area * np.abs(arm * y[:, 1]).max()  # [m³/s]
    # above this the relief alone would pass more than the whole displaced flow
    bound = PARAMS.boom.relief_pressure + displaced / PARAMS.boom.relief_gain
    assert PARAMS.boom.relief_pressure < peak["relief"] <= bound
    assert peak["none"] > bound  # without the relief the stop would overshoot


@pytest.mark.parametrize("makeup_gain", [PARAMS.makeup_gain, 0.0])
def test_cavitation_floor_keeps_pressures_physical(makeup_gain):
    """A stop after a fast descent pulls the rod side below tank pressure: it stays bounded.

    Bounded by the make-up valves and, without them, by the soft low-pressure oil alone.
    """
    params = dataclasses.replace(PARAMS, makeup_gain=makeup_gain)
    rig = dataclasses.replace(BOOM_RIG, hp=params.to_array())
    y = rk4(rig, rig.rest_state(0.8), [(0.0, -1.0), (1.5, 0.0)], 3.0, 1e-3)
    p_min = y[:, [3, 4]].min()
    assert p_min < PARAMS.tank_pressure  # the floor was exercised
    assert p_min >= 0.5 * PARAMS.cavitation_pressure


@pytest.mark.parametrize(("rig", "q0"), [(BOOM_RIG, 0.0), (STICK_RIG, -1.0)])
def test_neutral_spool_holds_the_load_with_leakage_only(rig, q0):
    y = rk4(rig, rig.rest_state(q0), [(0.0, 0.0)], 10.0, 1e-3)
    drift = abs(y[-1, 0] - y[0, 0]) / 10.0
    assert drift < DRIFT_BOUND
    assert np.abs(y[:, 1]).max() < DRIFT_BOUND
    leak_free = dataclasses.replace(rig, hp=with_cylinders(PARAMS, leakage=0.0).to_array())
    y0 = rk4(leak_free, leak_free.rest_state(q0), [(0.0, 0.0)], 10.0, 1e-3)
    assert np.array_equal(y0[-1], y0[0])  # the drift is all leakage


# ------------------------------------------------------------------------------- speeds


def closed_form_speed(j: int, u: float, q: float) -> float:
    """No-load, friction-free full-spool joint speed from the turbulent orifice law.

    Meter-in and meter-out edges of flow gain k in series with a piston of area ratio
    r = A_out/A_in: force balance p_in = r·p_out and both flows give
    Δp_in = (P_s − r·P_t)/(1 + r³) and ṡ = k·sqrt(Δp_in)/A_in.
    """
    cyl = CYLINDERS[j]
    k = PARAMS.discharge_coefficient * cyl.area_pa * math.sqrt(2 / PARAMS.density)
    extend = u * cyl.extension_sign > 0
    a_in, a_out = (cyl.cap_area, cyl.rod_area) if extend else (cyl.rod_area, cyl.cap_area)
    r = a_out / a_in
    dp_in = (PARAMS.supply_pressure - r * PARAMS.tank_pressure) / (1 + r**3)
    sd = math.copysign(k * math.sqrt(dp_in) / a_in, 1.0 if extend else -1.0)
    return sd / cylinder_state(HP, j, q)[1]


@pytest.mark.parametrize(
    ("rig", "u", "q0"),
    [(BOOM_RIG, 1.0, -0.4), (BOOM_RIG, -1.0, 0.6), (STICK_RIG, 1.0, -1.9), (STICK_RIG, -1.0, -1.0)],
)
def test_full_spool_reaches_the_documented_speed(rig, u, q0):
    assert all(c.area_pa == c.area_at == c.area_pb == c.area_bt for c in CYLINDERS)
    no_gravity = dataclasses.replace(rig, load=0.0)
    y = rk4(no_gravity, no_gravity.rest_state(q0), [(0.0, u)], 1.2, 1e-3)
    q, qd = y[-1, 0], y[-1, 1]
    q4, q5, _, _ = no_gravity.joints(q, qd)
    documented = function_speeds(HP, q4, q5)[rig.j, 0 if u > 0 else 1]
    assert math.copysign(1.0, qd) == u  # positive command, positive joint direction
    assert qd == pytest.approx(documented, rel=0.10)
    assert documented == pytest.approx(closed_form_speed(rig.j, u, q), rel=0.10)


def test_function_speed_table_is_realistic():
    """Full-range times of a 20-t excavator are a few seconds per function."""
    speeds = function_speeds(HP, 0.1, -1.2)
    assert np.all(speeds[:, 0] > 0) and np.all(speeds[:, 1] < 0)
    assert np.all((np.abs(speeds) > 0.15) & (np.abs(speeds) < 1.5))


# ------------------------------------------------------------------------------- integration


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
@pytest.mark.parametrize(
    ("rig", "q0", "schedule"),
    [
        (BOOM_RIG, 0.0, [(0.0, 1.0), (1.5, 0.0), (2.5, -1.0), (4.0, 0.0)]),
        (STICK_RIG, -1.5, [(0.0, -1.0), (1.0, 1.0), (2.0, 0.0), (3.0, 1.0), (4.0, 0.0)]),
    ],
)
def test_rk4_agrees_with_a_tight_reference(rig, q0, schedule, dt):
    y0 = rig.rest_state(q0)
    y = rk4(rig, y0, schedule, 5.0, dt)
    t = np.arange(y.shape[0]) * dt
    every = round(0.01 / dt)
    ref = reference(rig, y0, schedule, t[::every])
    # measured at 1 ms: 1.7e-7 rad (boom), 1.2e-6 rad (stick), pressures within 0.02 bar
    assert np.abs(y[::every, 0] - ref[:, 0]).max() < 2e-5  # [rad]
    assert np.abs(y[::every, 1] - ref[:, 1]).max() < 2e-4  # [rad/s]
    pressures = [3, 4, 6, 7]
    assert np.abs(y[::every][:, pressures] - ref[:, pressures]).max() < 0.5e5  # [Pa]
    assert np.ptp(ref[:, 0]) > 0.3  # the rig really moved


def test_rk4_is_stable_with_margin_at_twice_the_step():
    schedule = [(0.0, 1.0), (1.5, -1.0), (3.0, 0.0)]
    y0 = STICK_RIG.rest_state(-1.5)
    coarse = rk4(STICK_RIG, y0, schedule, 4.0, 2e-3)
    fine = rk4(STICK_RIG, y0, schedule, 4.0, 1e-3)[::2]
    assert np.all(np.isfinite(coarse))
    assert np.abs(coarse[:, 0] - fine[:, 0]).max() < 2e-3


# ------------------------------------------------------------------------------- energy


def test_hydraulic_power_in_exceeds_mechanical_power_out_when_lifting():
    y = rk4(BOOM_RIG, BOOM_RIG.rest_state(-0.3), [(0.0, 1.0)], 2.0, 1e-3)
    checked = 0
    for row in y[1500::50]:  # steady lifting after the start-up transient
        _, tau = BOOM_RIG.deriv(row, 1.0)
        p_mech = tau * row[1]
        p_hyd = hydraulic_power(HP, row[2:])
        assert 0.0 < p_mech <= p_hyd
        checked += 1
    assert checked >= 10


def test_end_stop_cushion_stops_the_loaded_boom_with_its_documented_damping():
    """Full spool into the boom's upper stop with the 5-t payload: the cushion gives.

    ``hydraulics.yaml`` documents a damping ratio of about 0.1 for the loaded boom, which
    rebounds at exp(-πζ/√(1 - ζ²)) = 0.73 of the impact speed; the oil in the chambers damps
    a little more. Without the cushion's damping the rebound would be 0.97. The stop penetrates
    less than the documented 9 mm.
    """
    y = rk4(BOOM_RIG, BOOM_RIG.rest_state(0.9), [(0.0, 1.0)], 2.0, 1e-3)
    c = PARAMS.boom
    s = np.array([cylinder_state(HP, 0, q)[0] for q in y[:, 0]]) - c.retracted_length
    k = int(np.argmax(s > c.stroke))
    assert k > 0 and y[k, 1] > 0.2  # it reached the stop, moving
    restitution = -y[k:, 1].min() / y[k, 1]
    assert 0.6 < restitution < 0.8
    assert 0.0 < s.max() - c.stroke < 0.009


@pytest.mark.parametrize("j", [0, 1])
def test_end_stop_force_is_every_cylinders_and_only_pushes_back(j):
    """1 mm beyond either end of the stroke, at rest and without pressure: n k_e 1 mm."""
    from scipy.optimize import brentq

    c = CYLINDERS[j]
    hp = HP
    other = BOOM_FIXED_STICK if j == 0 else STICK_FIXED_BOOM
    lo, hi = c.joint_range
    for end, beyond in ((c.stroke + 1e-3, 1.0), (-1e-3, -1.0)):

        def past(q, end=end):
            return cylinder_state(hp, j, q)[0] - c.retracted_length - end

        grid = np.linspace(lo - 0.3, hi + 0.3, 601)
        vals = [past(q) for q in grid]
        k = next(i for i in range(600) if vals[i] * vals[i + 1] < 0.0)
        q = brentq(past, grid[k], grid[k + 1], xtol=1e-14)
        _, arm = cylinder_state(hp, j, q)
        joints = (q, other) if j == 0 else (other, q)
        tau = joint_torques(hp, np.zeros(NH), *joints, 0.0, 0.0)[j]
        want = -beyond * c.cylinders * c.end_stiffness * 1e-3 * arm
        assert tau == pytest.approx(want, rel=1e-6)
        # moving out of the stop fast, the damper would pull: the cushion gives nothing then
        qd = -beyond * 0.5 / arm
        rates = (qd, 0.0) if j == 0 else (0.0, qd)
        tau = joint_torques(hp, np.zeros(NH), *joints, *rates)[j]
        sd = arm * qd
        friction = -(
            c.cylinders * c.viscous_friction * sd
            + c.cylinders * c.coulomb_friction * math.tanh(sd / c.friction_velocity)
        )
        assert tau == pytest.approx(friction * arm, rel=1e-9)


def test_commands_beyond_full_spool_are_full_spool():
    """A command outside [-1, 1] is clipped before the spool's lag: a full spool stays put."""
    hdot = np.empty(NH)
    h = np.array([1.0, 1e7, 1e6, -1.0, 1e6, 1e7])
    hydraulics_rhs(HP, h, np.array([2.0, -3.0]), 0.3, -1.5, 0.0, 0.0, hdot)
    assert (hdot[0], hdot[3]) == (0.0, 0.0)


# ------------------------------------------------------------------------------- numba off


def test_pure_python_fallback_gives_the_same_result():
    script = (
        "import numpy as np\n"
        "from tipover_core.hydraulics import HydraulicParams, hydraulics_rhs\n"
        "hp = HydraulicParams.default().to_array()\n"
        "h = np.array([0.3, 150e5, 60e5, -0.5, 90e5, 120e5]); hd = np.empty(6)\n"
        "t = hydraulics_rhs(hp, h, np.array([0.7, -2.0]), 0.2, -1.3, 0.1, -0.2, hd)\n"
        "print(repr([*t, *hd]))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, check=True)  # fmt: skip
    hdot = np.empty(NH)
    h = np.array([0.3, 150e5, 60e5, -0.5, 90e5, 120e5])
    taus = hydraulics_rhs(HP, h, np.array([0.7, -2.0]), 0.2, -1.3, 0.1, -0.2, hdot)
    assert np.allclose(eval(out.stdout), [*taus, *hdot], rtol=1e-12, atol=0.0)
