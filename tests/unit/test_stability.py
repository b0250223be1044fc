"""Stability measures against hand-computed values (tipover_core.stability)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tipover_core.errors import StateError
from tipover_core.stability import (
    N_MARGINS,
    MarginIndex,
    Margins,
    margins,
    margins_kernel,
    total_com,
)

G = 9.81


def test_margin_fields_are_in_buffer_order():
    """``Margins.from_array`` maps the kernel's buffer onto the fields by position."""
    import dataclasses

    assert [f.name for f in dataclasses.fields(Margins)] == [k.name.lower() for k in MarginIndex]
    buf = np.arange(float(N_MARGINS))
    got = Margins.from_array(buf)
    assert all(getattr(got, k.name.lower()) == float(k) for k in MarginIndex)


def at_rest(m, p, rear, front, inertia=None):
    """Margins of point masses (or bodies) with zero accelerations."""
    n = len(m)
    inertia = np.zeros(n) if inertia is None else inertia
    return margins(m, p, np.zeros((n, 2)), inertia, np.zeros(n), rear, front, g=G)


# Each case: masses [kg], positions [m], A, B, then hand results: M_front/g, R_front/g,
# M_rear/g, R_rear/g [kg·m], ZMP s along A->B [m], ZMP point, |B - A| [m].
STATIC_CASES = {
    # 2 masses, flat ground: M_f = 2000*2 + 500*(-1) = 3500, R_f = 4000; x_c = 4000/2500 = 1.6.
    "two_masses": (
        [2000.0, 500.0],
        [[1.0, 1.0], [4.0, 2.0]],
        [0.0, 0.0],
        [3.0, 0.0],
        3500.0,
        4000.0,
        2000.0 + 2000.0,
        4000.0,
        1.6,
        (1.6, 0.0),
        3.0,
    ),
    # 3 masses, one behind A: M_f = 5000 + 2000 - 2000, R_f = 7000; M_r = -1000 + 2000 + 10000,
    # R_r = 12000; x_c = 11000/4000 = 2.75.
    "three_masses": (
        [1000.0, 1000.0, 2000.0],
        [[-1.0, 0.5], [2.0, 1.0], [5.0, 3.0]],
        [0.0, 0.0],
        [4.0, 0.0],
        5000.0,
        7000.0,
        11000.0,
        12000.0,
        2.75,
        (2.75, 0.0),
        4.0,
    ),
    # 4 masses on a sloped ground line A=(-4,0), B=(0,3), u=(0.8,0.6): M_f = 1000*(3+2+1-2),
    # R_f = 6000; M_r = 1000*(1+2+3+6) = R_r; x_c = -1, s = (x_c - x_A)/0.8 = 3.75.
    "four_masses_sloped": (
        [1000.0] * 4,
        [[-3.0, 1.0], [-2.0, 2.0], [-1.0, 3.0], [2.0, 4.0]],
        [-4.0, 0.0],
        [0.0, 3.0],
        4000.0,
        6000.0,
        12000.0,
        12000.0,
        3.75,
        (-1.0, 2.25),
        5.0,
    ),
    # Past the front edge: M_f = 1000*2 - 1000*3 = -1000, R_f = 2000; x_c = 3.5 beyond B.
    "tipping_forward": (
        [1000.0, 1000.0],
        [[1.0, 1.0], [6.0, 1.0]],
        [0.0, 0.0],
        [3.0, 0.0],
        -1000.0,
        2000.0,
        7000.0,
        7000.0,
        3.5,
        (3.5, 0.0),
        3.0,
    ),
}


@pytest.mark.parametrize("case", STATIC_CASES.values(), ids=STATIC_CASES.keys())
def test_static_moment_and_zmp_at_rest_match_hand_balance(case):
    m, p, rear, front, mf, rf, mr, rr, s, zmp, length = case
    r = at_rest(m, p, rear, front)
    assert r.moment_front == pytest.approx(G * mf)
    assert r.moment_rear == pytest.approx(G * mr)
    assert r.moment_fraction_front == pytest.approx(mf / rf)
    assert r.moment_fraction_rear == pytest.approx(mr / rr)
    assert r.moment_fraction_min == pytest.approx(min(mf / rf, mr / rr))
    assert r.zmp_s == pytest.approx(s)
    assert (r.zmp_x, r.zmp_y) == pytest.approx(zmp)
    assert r.zmp_to_rear == pytest.approx(s)
    assert r.zmp_to_front == pytest.approx(length - s)


def test_zmp_at_rest_is_com_projection_and_ignores_inertias():
    m = [3000.0, 800.0, 400.0]
    p = [[-1.2, 0.9], [2.5, 3.0], [6.0, 1.0]]
    r = at_rest(m, p, [-2.0, 0.0], [1.0, 0.0], inertia=np.array([900.0, 300.0, 50.0]))
    com_x = (3000.0 * -1.2 + 800.0 * 2.5 + 400.0 * 6.0) / 4200.0
    assert r.zmp_x == pytest.approx(com_x)
    assert r.zmp_s == pytest.approx(com_x + 2.0)
    assert (r.com_x, r.com_y) == pytest.approx(total_com(m, p))


@pytest.mark.parametrize("a_x", [-2.0, 0.5, 1.0, 3.0])
def test_horizontal_acceleration_shifts_zmp_by_h_ax_over_g(a_x):
    h, x0 = 2.0, 1.5
    r = margins([1000.0], [[x0, h]], [[a_x, 0.0]], [0.0], [0.0], [0.0, 0.0], [3.0, 0.0], g=G)
    # d'Alembert force -m a_x at height h: moment balance about Z gives x_Z = x0 - h a_x / g.
    assert r.zmp_s == pytest.approx(x0 - h * a_x / G)
    assert r.zmp_to_front == pytest.approx(3.0 - (x0 - h * a_x / G))


def test_zmp_of_two_masses_with_common_horizontal_acceleration():
    # x_Z = x_c - a_x * y_c / g with y_c = (1000*1 + 3000*3)/4000 = 2.5, x_c = 1.25.
    m = [1000.0, 3000.0]
    p = [[2.0, 1.0], [1.0, 3.0]]
    r = margins(m, p, [[0.8, 0.0], [0.8, 0.0]], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [4.0, 0.0])
    assert r.zmp_s == pytest.approx(1.25 - 0.8 * 2.5 / G)


def test_zmp_is_undefined_in_free_fall():
    r = margins([1000.0], [[1.0, 1.0]], [[0.0, -G]], [0.0], [0.0], [0.0, 0.0], [3.0, 0.0], g=G)
    assert math.isnan(r.zmp_s) and math.isnan(r.zmp_to_front) and math.isnan(r.zmp_x)


def test_force_angle_hand_values_at_rest():
    # Mass 1000 kg at (2, 1); B = (3, 0): l = (1, -1), θ = π/4, |d| = 1.
    # A = (0, 0): l = (-2, -1), θ = atan(2), |d| = 2. |f| = 9810 N.
    r = at_rest([1000.0], [[2.0, 1.0]], [0.0, 0.0], [3.0, 0.0])
    assert r.fa_angle_front == pytest.approx(math.pi / 4)
    assert r.fa_front == pytest.approx(math.pi / 4 * 1.0 * 9810.0)
    assert r.fa_angle_rear == pytest.approx(math.atan(2.0))
    assert r.fa_rear == pytest.approx(math.atan(2.0) * 2.0 * 9810.0)
    assert r.fa_min == pytest.approx(min(r.fa_front, r.fa_rear))


def test_force_angle_hand_value_with_angular_acceleration():
    # n_r = -I α = -1000 N·m; about B, l = (1, -1): f_n = n_r (l_y, -l_x)/|l|² = (500, 500),
    # f* = (500, -9310); its moment about B is 9810 - 1000 = 8810 N·m = |d||f*|.
    r = margins([1000.0], [[2.0, 1.0]], [[0.0, 0.0]], [500.0], [2.0], [0.0, 0.0], [3.0, 0.0], g=G)
    theta = math.acos((500.0 * 1.0 + 9310.0 * 1.0) / (math.hypot(500.0, 9310.0) * math.sqrt(2)))
    assert r.fa_angle_front == pytest.approx(theta)
    assert r.fa_front == pytest.approx(theta * 8810.0)


@pytest.mark.parametrize("edge", ["front", "rear"])
def test_force_angle_sign_flips_exactly_as_com_passes_edge(edge):
    rear, front = np.array([0.0, 0.0]), np.array([3.0, 0.0])
    x_edge = front[0] if edge == "front" else rear[0]
    inside = -1.0 if edge == "front" else 1.0  # direction from the edge into the support
    # Base fixed behind, payload sweeping: x_c = (2000*1 + 500*x)/2500 crosses the edge at
    # x = (2500 x_edge - 2000)/500.
    x_cross = (2500.0 * x_edge - 2000.0) / 500.0
    for dx in (-1e-3, -1e-7, 1e-7, 1e-3, 0.5):
        x = x_cross - inside * dx  # dx > 0: payload beyond the crossing, COM past the edge
        r = at_rest([2000.0, 500.0], [[1.0, 0.8], [x, 2.0]], rear, front)
        beta = r.fa_front if edge == "front" else r.fa_rear
        angle = r.fa_angle_front if edge == "front" else r.fa_angle_rear
        assert np.sign(beta) == -np.sign(dx)
        assert np.sign(angle) == -np.sign(dx)
    r = at_rest([1000.0], [[x_edge, 1.0]], rear, front)
    assert (r.fa_front if edge == "front" else r.fa_rear) == 0.0


def test_force_angle_sign_agrees_with_zmp_side_under_dynamics():
    # Two routes to "the force line passes inside": FA's σ and the ZMP's side of each edge.
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(1, 5))
        m = rng.uniform(100.0, 5000.0, n)
        p = np.column_stack([rng.uniform(-3.0, 6.0, n), rng.uniform(0.2, 4.0, n)])
        a = rng.normal(0.0, 3.0, (n, 2))
        r = margins(m, p, a, rng.uniform(0, 2000, n), rng.normal(0, 2, n), [0, 0], [3, 0.1])
        if math.isnan(r.zmp_s) or min(abs(r.zmp_to_front), abs(r.zmp_to_rear)) < 1e-9:
            continue
        assert np.sign(r.fa_front) == np.sign(r.zmp_to_front)
        assert np.sign(r.fa_rear) == np.sign(r.zmp_to_rear)


def test_energy_margin_single_mass_by_hand():
    # λ = p_c - E: about B = (3, 0.5), λ = (-1, 0.5); about A = (0, 0), λ = (2, 1).
    r = at_rest([1000.0], [[2.0, 1.0]], [0.0, 0.0], [3.0, 0.5])
    assert r.energy_front == pytest.approx(9810.0 * (math.sqrt(1.25) - 0.5))
    assert r.energy_rear == pytest.approx(9810.0 * (math.sqrt(5.0) - 1.0))
    assert r.energy_min == pytest.approx(r.energy_front)


def test_energy_margin_negative_beyond_edge():
    beyond = at_rest([1000.0], [[4.0, 1.0]], [0.0, 0.0], [3.0, 0.0])  # λ = (1, 1) past B
    assert beyond.energy_front == pytest.approx(-9810.0 * (math.sqrt(2.0) - 1.0))
    behind = at_rest([1000.0], [[-0.5, 2.0]], [0.0, 0.0], [3.0, 0.0])  # λ = (-0.5, 2) past A
    assert behind.energy_rear == pytest.approx(-9810.0 * (math.sqrt(4.25) - 2.0))


def test_total_com_by_hand():
    assert total_com([1.0, 3.0], [[0.0, 0.0], [4.0, 2.0]]) == pytest.approx([3.0, 1.5])


def test_kernel_fills_every_field_in_index_order():
    out = np.full(N_MARGINS, np.nan)
    margins_kernel(
        np.array([1000.0, 200.0]),
        np.array([[1.0, 1.0], [2.0, 2.0]]),
        np.zeros((2, 2)),
        np.zeros(2),
        np.zeros(2),
        np.array([0.0, 0.0]),
        np.array([3.0, 0.0]),
        G,
        out,
    )
    assert np.all(np.isfinite(out))
    assert out[MarginIndex.COM_X] == pytest.approx(1400.0 / 1200.0)
    tagged = Margins.from_array(np.arange(N_MARGINS, dtype=float))
    for k in MarginIndex:
        assert getattr(tagged, k.name.lower()) == float(k)


def test_pure_python_path_matches_jit():
    # NUMBA_DISABLE_JIT=1 must run the same code as plain Python and give the same numbers.
    args = (
        [1000.0, 300.0],
        [[1.0, 1.2], [4.0, 3.0]],
        [[0.4, -0.3], [1.0, 2.0]],
        [200.0, 50.0],
        [0.7, -1.5],
        [0.0, 0.0],
        [3.0, 0.2],
    )
    code = (
        "import json, sys; from tipover_core.stability import margins; "
        "from dataclasses import asdict; print(json.dumps(asdict(margins(*json.loads("
        "sys.argv[1])))))"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.run(
        [sys.executable, "-c", code, json.dumps(args)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=Path(__file__).parent,
    )
    pure = json.loads(proc.stdout)
    jit = margins(*args)
    for name, value in pure.items():
        assert getattr(jit, name) == pytest.approx(value, rel=1e-12), name


@pytest.mark.parametrize(
    ("kwargs", "what"),
    [
        ({"m": [1.0, -1.0]}, "m"),
        ({"p": [[0.0, 0.0]]}, "p"),
        ({"a": [[0.0, math.nan], [0.0, 0.0]]}, "a"),
        ({"edge_front": [0.0, 0.0]}, "edge_front"),
        ({"g": 0.0}, "g"),
    ],
)
def test_invalid_input_raises_state_error(kwargs, what):
    args = {
        "m": [1.0, 2.0],
        "p": [[0.0, 1.0], [1.0, 1.0]],
        "a": np.zeros((2, 2)),
        "inertia": [0.0, 0.0],
        "alpha": [0.0, 0.0],
        "edge_rear": [0.0, 0.0],
        "edge_front": [2.0, 0.0],
    } | kwargs
    with pytest.raises(StateError, match=what):
        margins(**args)
