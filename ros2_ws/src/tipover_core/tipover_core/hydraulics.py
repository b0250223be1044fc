"""Hydraulic actuation of the boom and the stick: valves, cylinder pressures, joint torques.

One module, though over 400 lines: the parameters (:class:`CylinderParams`,
:class:`HydraulicParams`, their packed array) and the compiled kernels that read that array
by offset must change together.

The paper defers the hydraulics to its reference [1]; this is the standard lumped-fluid model of
a valve-controlled cylinder, one per *function* (boom: two cylinders in parallel, stick: one):

* **Spool.** A four-way, critically lapped proportional valve. The normalized spool ``xv``
  follows the command ``u`` (clipped to [-1, 1]) as a first-order lag with time constant
  ``τ_s``, its rate capped at ``spool_rate_limit`` [1/s].
* **Metering edges.** With the spool opening ``y = ±xv`` (the sign maps the command to the
  joint's direction, see below), ``y > 0`` opens P→A and B→T, ``y < 0`` opens P→B and A→T, each
  edge of area ``A_max·|y|``. Orifice flow with a laminar region around Δp = 0::

      Q = Cd·A·sqrt(2/ρ)·Δp / (Δp² + Δp_tr²)^(1/4)

  which tends to ``Cd·A·sqrt(2|Δp|/ρ)·sign(Δp)`` for |Δp| ≫ Δp_tr. A load-holding check valve
  in the P port stops reverse flow from a chamber into the supply. Each edge also leaks with a
  small laminar conductance (spool clearance), which is all that flows when the spool is centred.
* **Supply and tank.** Constant pressures ``P_s`` and ``P_t`` (the pump and its main relief are
  an ideal constant-pressure source).
* **Chambers.** ``ṗ = β_eff(p)/V·(Q − A·ṡ)``, ``V_A = V_A0 + A_A·s``,
  ``V_B = V_B0 + A_B·(stroke − s)``, with ``s`` the piston position from fully retracted and
  ``V_0`` the hose and dead volumes.
* **Port relief and make-up valves** on each chamber, to tank: relief flow
  ``K_r·max(p − p_relief, 0)`` (a steep linear override), make-up (anti-cavitation) flow from
  tank ``K_mu·max(P_t − Δp_crack − p, 0)``. The cross-port relief of some valves would move the
  oil into the other chamber instead; both cap each chamber the same way.
* **Cavitation floor.** Entrained air makes the oil soft at low pressure:
  ``β_eff = β·max(1 − exp(−(p − p_cav)/p_air), f_min)``, so a chamber emptied faster than it can
  be filled decays towards ``p_cav`` instead of going negative. Should an integrator step still
  land below ``p_cav``, the pressure relaxes back with time constant ``τ_cav`` (a numerical
  guard, continuous with the model at ``p = p_cav``).
* **Cylinder force** (positive pushes the pins apart, extending)::

      F = p_A·A_A − p_B·A_B − b·ṡ − F_c·tanh(ṡ/v_c) + F_end

  with viscous plus smoothed Coulomb seal friction and an end-of-stroke cushion ``F_end``: a
  stiff spring–damper penalty acting only beyond either end of the stroke and never pulling.
* **Geometry** (:mod:`tipover_core.cylinder_geometry`): ``L(q)`` by the law of cosines,
  joint torque ``τ = F·dL/dq`` by virtual work.

Directions. The boom cylinders lie under the boom: extending them raises the boom
(``dL/dq4 > 0``). The stick cylinder sits on top of the boom and pushes the stick's rear
extension: extending it folds the stick in (``dL/dq5 < 0``). The command sign follows
docs/conventions.md: ``u > 0`` moves the joint in its positive direction, so ``u_boom > 0``
extends the boom cylinders and ``u_stick > 0`` retracts the stick cylinder (stick out). The
parameters carry that sign (``extension_sign``), derived from the pin geometry.

State (``NH = 6``), Pa absolute::

    h = [xv_boom, pA_boom, pB_boom, xv_stick, pA_stick, pB_stick]      (A cap side, B rod side)

Integration. The stiffness is set for the fast integrator (classical RK4 at dt = 1 ms). The
fastest modes are a chamber near its dead volume ``V_0`` at low pressure (the entrained-air
term), fully open edges near Δp = 0 (``Δp_tr``), and the relief and make-up gains. On a
one-joint rig with full-spool reversals into the end stops RK4 stays stable up to 5 ms; the
worst linearization over a grid of states allows 1.65 ms (``bench/bench_hydraulics.py``
reruns the rig; ``data/hydraulics.yaml`` gives the reasoning for each value).

The compiled kernels read the parameters from the flat array of
:meth:`HydraulicParams.to_array`; nothing else of this module is needed in a hot loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from importlib import resources
from typing import Any

import numpy as np
from scipy.optimize import brentq

from tipover_core import yaml_io
from tipover_core._jit import njit
from tipover_core.cylinder_geometry import cosine_law_constants, length_and_arm
from tipover_core.errors import ModelError, StateError

NH = 6
"""Length of the hydraulic state vector ``h``."""

_BAR = 1e5  # [Pa]
_LPM = 1e-3 / 60.0  # [m³/s] per L/min

# Layout of the packed array: global entries first, then one block of _NF entries per function.
(_PS, _PT, _BETA, _DPTR2, _PAIR, _PCAV, _FMIN, _RELAX, _PMU, _KMU, _PBACK) = range(11)
_F0 = 11
(_AA, _AB, _STROKE, _LRET, _SUMSQ, _TWOPROD, _THETA0, _DIR, _VA0, _VB0,
 _KPA, _KAT, _KPB, _KBT, _INVTAU, _RATE, _GLEAK, _BV, _FC, _VC, _KE, _CE,
 _PREL, _KREL) = range(24)  # fmt: skip
_NF = 24
HP_SIZE = _F0 + 2 * _NF
"""Length of the packed parameter array."""

_JOINT_SAMPLES = 201  # joint angles checked when validating the cylinder geometry
_MAY_BE_ZERO = {"area_pa", "area_at", "area_pb", "area_bt", "leakage", "viscous_friction",
                "coulomb_friction", "end_stiffness", "end_damping", "relief_gain"}  # fmt: skip


@dataclass(frozen=True)
class CylinderParams:
    """One hydraulic function (valve, cylinders, pins), SI units.

    Attributes:
        cylinders: number of identical cylinders in parallel [1].
        bore: piston diameter [m].
        rod: rod diameter [m].
        stroke: piston travel between the end stops [m].
        retracted_length: pin-to-pin length fully retracted [m].
        base_pin: base pin (x, y) from the joint, carrying link's axes [m]
            (see :mod:`tipover_core.cylinder_geometry`).
        rod_pin: rod pin (x, y) from the joint, turning link's axes [m].
        joint_range: (min, max) joint angle the stroke must cover [rad].
        dead_volume_cap: cap-side volume at s = 0: hoses, pipes, dead space [m³].
        dead_volume_rod: rod-side volume at s = stroke [m³].
        area_pa: P→A metering area at full spool [m²].
        area_at: A→T metering area at full spool [m²].
        area_pb: P→B metering area at full spool [m²].
        area_bt: B→T metering area at full spool [m²].
        spool_time_constant: first-order lag of the spool [s].
        spool_rate_limit: largest spool speed [1/s] (normalized stroke per second; inf = none).
        leakage: laminar leakage conductance of each metering edge [m³/(s·Pa)].
        viscous_friction: viscous friction per cylinder [N·s/m].
        coulomb_friction: Coulomb (seal) friction per cylinder [N].
        friction_velocity: velocity scale of the tanh Coulomb term [m/s].
        end_stiffness: end-of-stroke cushion stiffness per cylinder [N/m].
        end_damping: end-of-stroke cushion damping per cylinder [N·s/m].
        relief_pressure: port relief cracking pressure [Pa].
        relief_gain: port relief flow per pressure above cracking [m³/(s·Pa)].
    """

    cylinders: int
    bore: float
    rod: float
    stroke: float
    retracted_length: float
    base_pin: tuple[float, float]
    rod_pin: tuple[float, float]
    joint_range: tuple[float, float]
    dead_volume_cap: float
    dead_volume_rod: float
    area_pa: float
    area_at: float
    area_pb: float
    area_bt: float
    spool_time_constant: float
    spool_rate_limit: float
    leakage: float
    viscous_friction: float
    coulomb_friction: float
    friction_velocity: float
    end_stiffness: float
    end_damping: float
    relief_pressure: float
    relief_gain: float

    def __post_init__(self) -> None:
        """Check the values and that the stroke covers the joint range with one sign of arm."""
        for f in fields(self):
            value = getattr(self, f.name)
            for v in value if isinstance(value, tuple) else (value,):
                finite = isinstance(v, int | float) and math.isfinite(v)
                if not (finite or (f.name == "spool_rate_limit" and v == math.inf)):
                    raise ModelError(f"{f.name} must be a number, got {value!r}")
            if isinstance(value, tuple):
                continue
            least = 0.0 if f.name in _MAY_BE_ZERO else math.ulp(0.0)
            if not value >= least:
                raise ModelError(f"{f.name} must be {'>=' if least == 0 else '>'} 0, got {value!r}")
        if not self.rod < self.bore:
            raise ModelError(f"rod diameter {self.rod} m must be below the bore {self.bore} m")
        if not self.joint_range[0] < self.joint_range[1]:
            raise ModelError(f"joint_range must be (min, max), got {self.joint_range!r}")
        q = np.linspace(*self.joint_range, _JOINT_SAMPLES)
        consts = cosine_law_constants(self.base_pin, self.rod_pin)
        length, arm = np.array([length_and_arm(*consts, qi) for qi in q]).T
        if not (np.all(arm > 0) or np.all(arm < 0)):
            raise ModelError(f"moment arm changes sign over {self.joint_range} rad: "
                             f"from {arm.min():.3f} to {arm.max():.3f} m")  # fmt: skip
        s = length - self.retracted_length
        if s.min() < 0 or s.max() > self.stroke:
            raise ModelError(
                f"joint range {self.joint_range} rad needs piston positions "
                f"{s.min():.3f}..{s.max():.3f} m, outside [0, {self.stroke}] m"
            )

    @property
    def cap_area(self) -> float:
        """Total piston (cap side) area of the function's cylinders [m²]."""
        return self.cylinders * math.pi / 4.0 * self.bore**2

    @property
    def rod_area(self) -> float:
        """Total annulus (rod side) area of the function's cylinders [m²]."""
        return self.cylinders * math.pi / 4.0 * (self.bore**2 - self.rod**2)

    @property
    def extension_sign(self) -> float:
        """Sign of ``dL/dq`` over the joint range: +1 if extending turns the joint positively."""
        consts = cosine_law_constants(self.base_pin, self.rod_pin)
        return math.copysign(1.0, length_and_arm(*consts, sum(self.joint_range) / 2)[1])

    @classmethod
    def from_dict(cls, d: dict[str, Any], name: str) -> CylinderParams:
        """Build from a function's YAML section (units in the key names, converted here)."""
        _check_keys(d, _CYLINDER_KEYS, f"hydraulics.{name}")
        rate = d["spool_rate_limit_per_s"]
        try:
            return cls(
                cylinders=int(d["cylinders"]),
                bore=1e-3 * d["bore_mm"],
                rod=1e-3 * d["rod_mm"],
                stroke=1e-3 * d["stroke_mm"],
                retracted_length=1e-3 * d["retracted_length_mm"],
                base_pin=_pair(d["base_pin_m"]),
                rod_pin=_pair(d["rod_pin_m"]),
                joint_range=_pair(d["joint_range_rad"]),
                dead_volume_cap=1e-3 * d["dead_volume_cap_l"],
                dead_volume_rod=1e-3 * d["dead_volume_rod_l"],
                area_pa=1e-6 * d["valve_area_pa_mm2"],
                area_at=1e-6 * d["valve_area_at_mm2"],
                area_pb=1e-6 * d["valve_area_pb_mm2"],
                area_bt=1e-6 * d["valve_area_bt_mm2"],
                spool_time_constant=float(d["spool_time_constant_s"]),
                spool_rate_limit=math.inf if rate is None else float(rate),
                leakage=d["leakage_lpm_per_100bar"] * _LPM / (100 * _BAR),
                viscous_friction=float(d["viscous_friction_n_s_per_m"]),
                coulomb_friction=float(d["coulomb_friction_n"]),
                friction_velocity=float(d["friction_velocity_m_s"]),
                end_stiffness=float(d["end_stiffness_n_per_m"]),
                end_damping=float(d["end_damping_n_s_per_m"]),
                relief_pressure=_BAR * d["relief_pressure_bar"],
                relief_gain=d["relief_flow_lpm"] * _LPM / (_BAR * d["relief_override_bar"]),
            )
        except ModelError as err:
            raise ModelError(f"hydraulics.{name}: {err}") from None
        except (TypeError, ValueError, ZeroDivisionError) as err:
            raise ModelError(f"hydraulics.{name}: bad value ({err})") from None


@dataclass(frozen=True)
class HydraulicParams:
    """The machine's hydraulics, SI units.

    Attributes:
        boom: boom function (q4).
        stick: stick function (q5).
        supply_pressure: constant supply pressure P_s [Pa].
        tank_pressure: tank (return line) pressure P_t [Pa].
        bulk_modulus: oil bulk modulus β without air [Pa].
        density: oil density ρ [kg/m³].
        discharge_coefficient: orifice discharge coefficient Cd [1].
        laminar_transition: Δp_tr of the orifice law [Pa].
        air_pressure_scale: p_air of the effective bulk modulus [Pa].
        cavitation_pressure: p_cav, absolute pressure at which the oil is all gas [Pa].
        min_modulus_fraction: f_min, floor of β_eff/β [1].
        cavitation_relax_time: τ_cav of the guard below p_cav [s].
        makeup_crack: make-up valves open below P_t minus this [Pa].
        makeup_gain: make-up flow per pressure below opening [m³/(s·Pa)]; 0 = no make-up valves.
        holding_back_pressure: unloaded chamber's pressure in :func:`holding_pressures` [Pa].
    """

    boom: CylinderParams
    stick: CylinderParams
    supply_pressure: float
    tank_pressure: float
    bulk_modulus: float
    density: float
    discharge_coefficient: float
    laminar_transition: float
    air_pressure_scale: float
    cavitation_pressure: float
    min_modulus_fraction: float
    cavitation_relax_time: float
    makeup_crack: float
    makeup_gain: float
    holding_back_pressure: float

    def __post_init__(self) -> None:
        """Check that pressures are ordered and every scalar is finite and positive."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, CylinderParams):
                continue
            least = 0.0 if f.name == "makeup_gain" else math.ulp(0.0)  # no make-up valves: 0
            if not (math.isfinite(value) and value >= least):
                raise ModelError(f"{f.name} must be finite and {'>=' if least == 0 else '>'} 0, "
                                 f"got {value!r}")  # fmt: skip
        if not self.cavitation_pressure < self.tank_pressure < self.supply_pressure:
            raise ModelError("pressures must satisfy cavitation < tank < supply, got "
                             f"{self.cavitation_pressure}, {self.tank_pressure}, "
                             f"{self.supply_pressure} Pa")  # fmt: skip
        if not self.min_modulus_fraction < 1:
            raise ModelError(f"min_modulus_fraction must be < 1, got {self.min_modulus_fraction}")
        for cyl in (self.boom, self.stick):
            if not self.tank_pressure < self.holding_back_pressure < cyl.relief_pressure:
                raise ModelError(f"holding_back_pressure {self.holding_back_pressure} Pa must "
                                 f"lie between tank and relief pressure")  # fmt: skip

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> HydraulicParams:
        """Build from the ``hydraulics`` YAML section (units in the key names, converted here).

        Raises:
            ModelError: a key is missing or unknown, or a value is invalid.
        """
        _check_keys(d, _GLOBAL_KEYS | {"boom", "stick"}, "hydraulics")
        try:
            return cls(
                boom=CylinderParams.from_dict(d["boom"], "boom"),
                stick=CylinderParams.from_dict(d["stick"], "stick"),
                supply_pressure=_BAR * d["supply_pressure_bar"],
                tank_pressure=_BAR * d["tank_pressure_bar"],
                bulk_modulus=1e9 * d["bulk_modulus_gpa"],
                density=float(d["density_kg_m3"]),
                discharge_coefficient=float(d["discharge_coefficient"]),
                laminar_transition=_BAR * d["laminar_transition_bar"],
                air_pressure_scale=_BAR * d["air_pressure_scale_bar"],
                cavitation_pressure=_BAR * d["cavitation_pressure_bar"],
                min_modulus_fraction=float(d["min_modulus_fraction"]),
                cavitation_relax_time=float(d["cavitation_relax_time_s"]),
                makeup_crack=_BAR * d["makeup_crack_bar"],
                makeup_gain=d["makeup_flow_lpm"] * _LPM / (_BAR * d["makeup_override_bar"]),
                holding_back_pressure=_BAR * d["holding_back_pressure_bar"],
            )
        except ModelError:
            raise
        except (TypeError, ValueError, ZeroDivisionError) as err:
            raise ModelError(f"hydraulics: bad value ({err})") from None

    @classmethod
    def default(cls) -> HydraulicParams:
        """The bundled parameters, ``tipover_core/data/hydraulics.yaml``."""
        text = resources.files("tipover_core.data").joinpath("hydraulics.yaml").read_text()
        return cls.from_dict(yaml_io.safe_load(text)["hydraulics"])

    def to_array(self) -> np.ndarray:
        """Pack into the flat float64 array read by the compiled kernels (``HP_SIZE``,)."""
        hp = np.zeros(HP_SIZE)
        hp[_PS] = self.supply_pressure
        hp[_PT] = self.tank_pressure
        hp[_BETA] = self.bulk_modulus
        hp[_DPTR2] = self.laminar_transition**2
        hp[_PAIR] = self.air_pressure_scale
        hp[_PCAV] = self.cavitation_pressure
        hp[_FMIN] = self.min_modulus_fraction
        hp[_RELAX] = 1.0 / self.cavitation_relax_time
        hp[_PMU] = self.tank_pressure - self.makeup_crack
        hp[_KMU] = self.makeup_gain
        hp[_PBACK] = self.holding_back_pressure
        orifice = self.discharge_coefficient * math.sqrt(2.0 / self.density)
        for j, c in enumerate((self.boom, self.stick)):
            o = _F0 + j * _NF
            n = c.cylinders
            hp[o + _AA] = c.cap_area
            hp[o + _AB] = c.rod_area
            hp[o + _STROKE] = c.stroke
            hp[o + _LRET] = c.retracted_length
            hp[o + _SUMSQ], hp[o + _TWOPROD], hp[o + _THETA0] = cosine_law_constants(
                c.base_pin, c.rod_pin
            )
            hp[o + _DIR] = c.extension_sign
            hp[o + _VA0] = c.dead_volume_cap
            hp[o + _VB0] = c.dead_volume_rod
            hp[o + _KPA] = orifice * c.area_pa
            hp[o + _KAT] = orifice * c.area_at
            hp[o + _KPB] = orifice * c.area_pb
            hp[o + _KBT] = orifice * c.area_bt
            hp[o + _INVTAU] = 1.0 / c.spool_time_constant
            hp[o + _RATE] = c.spool_rate_limit
            hp[o + _GLEAK] = c.leakage
            hp[o + _BV] = n * c.viscous_friction
            hp[o + _FC] = n * c.coulomb_friction
            hp[o + _VC] = c.friction_velocity
            hp[o + _KE] = n * c.end_stiffness
            hp[o + _CE] = n * c.end_damping
            hp[o + _PREL] = c.relief_pressure
            hp[o + _KREL] = c.relief_gain
        return hp


_GLOBAL_KEYS = {
    "supply_pressure_bar", "tank_pressure_bar", "bulk_modulus_gpa", "density_kg_m3",
    "discharge_coefficient", "laminar_transition_bar", "air_pressure_scale_bar",
    "cavitation_pressure_bar", "min_modulus_fraction", "cavitation_relax_time_s",
    "makeup_crack_bar", "makeup_flow_lpm", "makeup_override_bar", "holding_back_pressure_bar",
}  # fmt: skip
_CYLINDER_KEYS = {
    "cylinders", "bore_mm", "rod_mm", "stroke_mm", "retracted_length_mm", "base_pin_m",
    "rod_pin_m", "joint_range_rad", "dead_volume_cap_l", "dead_volume_rod_l",
    "valve_area_pa_mm2", "valve_area_at_mm2", "valve_area_pb_mm2", "valve_area_bt_mm2",
    "spool_time_constant_s", "spool_rate_limit_per_s", "leakage_lpm_per_100bar",
    "viscous_friction_n_s_per_m", "coulomb_friction_n", "friction_velocity_m_s",
    "end_stiffness_n_per_m", "end_damping_n_s_per_m", "relief_pressure_bar", "relief_flow_lpm",
    "relief_override_bar",
}  # fmt: skip


def _check_keys(d: Any, expected: set[str], where: str) -> None:
    if not isinstance(d, dict):
        raise ModelError(f"{where}: expected a mapping, got {type(d).__name__}")
    missing, unknown = expected - d.keys(), d.keys() - expected
    if missing or unknown:
        raise ModelError(f"{where}: missing keys {sorted(missing)}, unknown keys {sorted(unknown)}")


def _pair(v: Any) -> tuple[float, float]:
    if len(v) != 2:
        raise ValueError(f"expected [x, y], got {v!r}")
    return float(v[0]), float(v[1])


# --------------------------------------------------------------------------- compiled kernels


@njit
def _orifice(k: float, dp: float, dp_tr2: float) -> float:
    """Orifice flow [m³/s] for flow gain ``k = Cd·A·sqrt(2/ρ)`` and pressure drop ``dp``."""
    return k * dp / math.sqrt(math.sqrt(dp * dp + dp_tr2))


@njit
def _valve_flows(hp, o, y, pa, pb):
    """Chamber inflows and port flows of one function.

    Args:
        hp: packed parameters.
        o: offset of the function's block in ``hp``.
        y: spool opening in cylinder terms, [-1, 1] (> 0 opens P→A and B→T).
        pa: cap-side pressure [Pa].
        pb: rod-side pressure [Pa].

    Returns:
        ``(q_a, q_b, q_supply, q_tank)`` [m³/s]: net inflow into each chamber, flow drawn from
        the supply and net flow returned to tank. ``q_a`` depends on ``pa`` only, ``q_b`` on
        ``pb`` only, both non-increasing (strictly with leakage or an open edge).
    """
    ps, pt, tr2 = hp[_PS], hp[_PT], hp[_DPTR2]
    # only the two edges of the spool's side are open (the others pass zero: not evaluated)
    q_pa = q_pb = q_at = q_bt = 0.0
    if y > 0.0:
        q_pa = max(_orifice(hp[o + _KPA] * y, ps - pa, tr2), 0.0)  # P-port check valve
        q_bt = _orifice(hp[o + _KBT] * y, pb - pt, tr2)
    elif y < 0.0:
        q_pb = max(_orifice(hp[o + _KPB] * -y, ps - pb, tr2), 0.0)
        q_at = _orifice(hp[o + _KAT] * -y, pa - pt, tr2)
    g = hp[o + _GLEAK]
    leak_in = g * (2.0 * ps - pa - pb)
    leak_out = g * (pa + pb - 2.0 * pt)
    rel_a = hp[o + _KREL] * max(pa - hp[o + _PREL], 0.0)
    rel_b = hp[o + _KREL] * max(pb - hp[o + _PREL], 0.0)
    mu_a = hp[_KMU] * max(hp[_PMU] - pa, 0.0)
    mu_b = hp[_KMU] * max(hp[_PMU] - pb, 0.0)
    q_a = q_pa - q_at + g * (ps + pt - 2.0 * pa) - rel_a + mu_a
    q_b = q_pb - q_bt + g * (ps + pt - 2.0 * pb) - rel_b + mu_b
    q_supply = q_pa + q_pb + leak_in
    q_tank = q_at + q_bt + leak_out + rel_a + rel_b - mu_a - mu_b
    return q_a, q_b, q_supply, q_tank


@njit
def _pressure_rate(hp, p, volume, q_net):
    """``ṗ`` [Pa/s] of a chamber of ``volume`` [m³] at pressure ``p`` with net inflow ``q_net``."""
    beta, pcav, fmin = hp[_BETA], hp[_PCAV], hp[_FMIN]
    if p >= pcav:
        f = max(1.0 - math.exp(-(p - pcav) / hp[_PAIR]), fmin)
        return beta * f / volume * q_net
    return beta * fmin / volume * q_net + (pcav - p) * hp[_RELAX]


@njit
def _cylinder_force(hp, o, pa, pb, s, sd):
    """Extension force [N] of a function at piston position ``s`` [m] and speed ``sd`` [m/s]."""
    f = pa * hp[o + _AA] - pb * hp[o + _AB] - hp[o + _BV] * sd
    f -= hp[o + _FC] * math.tanh(sd / hp[o + _VC])
    stroke = hp[o + _STROKE]
    if s < 0.0:
        f += max(-hp[o + _KE] * s - hp[o + _CE] * sd, 0.0)
    elif s > stroke:
        f -= max(hp[o + _KE] * (s - stroke) + hp[o + _CE] * sd, 0.0)
    return f


@njit
def _geometry(hp, o, q):
    return length_and_arm(hp[o + _SUMSQ], hp[o + _TWOPROD], hp[o + _THETA0], q)


@njit
def _function_rhs(hp, o, u, xv, pa, pb, q, qd, hdot, k):
    """Write ``(ẋv, ṗA, ṗB)`` of one function into ``hdot[k:k+3]``; return its joint torque."""
    uc = min(max(u, -1.0), 1.0)
    rate = (uc - xv) * hp[o + _INVTAU]
    lim = hp[o + _RATE]
    hdot[k] = min(max(rate, -lim), lim)
    length, arm = _geometry(hp, o, q)
    s = length - hp[o + _LRET]
    sd = arm * qd
    y = hp[o + _DIR] * min(max(xv, -1.0), 1.0)
    q_a, q_b, _, _ = _valve_flows(hp, o, y, pa, pb)
    stroke = hp[o + _STROKE]
    sc = min(max(s, 0.0), stroke)  # the cushion penetration never shrinks a chamber below V0
    aa, ab = hp[o + _AA], hp[o + _AB]
    hdot[k + 1] = _pressure_rate(hp, pa, hp[o + _VA0] + aa * sc, q_a - aa * sd)
    hdot[k + 2] = _pressure_rate(hp, pb, hp[o + _VB0] + ab * (stroke - sc), q_b + ab * sd)
    return _cylinder_force(hp, o, pa, pb, s, sd) * arm


@njit
def hydraulics_rhs(hp, h, u, q4, q5, qd4, qd5, hdot):
    """Hydraulic state derivative and joint torques.

    Args:
        hp: packed parameters (:meth:`HydraulicParams.to_array`).
        h: hydraulic state (NH,): spool positions [1] and chamber pressures [Pa absolute].
        u: valve commands (2,) [1], boom then stick, clipped to [-1, 1] here.
        q4: boom angle [rad].
        q5: stick angle [rad].
        qd4: boom rate [rad/s].
        qd5: stick rate [rad/s].
        hdot: output (NH,), receives dh/dt.

    Returns:
        ``(tau4, tau5)``: generalized forces of the cylinders on q4 and q5 [N·m].
    """
    tau4 = _function_rhs(hp, _F0, u[0], h[0], h[1], h[2], q4, qd4, hdot, 0)
    tau5 = _function_rhs(hp, _F0 + _NF, u[1], h[3], h[4], h[5], q5, qd5, hdot, 3)
    return tau4, tau5


@njit
def cylinder_state(hp, j, q):
    """Cylinder length and moment arm of function ``j`` (0 boom, 1 stick).

    Args:
        hp: packed parameters.
        j: function index.
        q: its joint angle (q4 or q5) [rad].

    Returns:
        ``(L [m] pin to pin, dL/dq [m/rad])``.
    """
    return _geometry(hp, _F0 + j * _NF, q)


@njit
def joint_torques(hp, h, q4, q5, qd4, qd5):
    """Cylinder torques on the joints for a given state, without derivatives.

    Args:
        hp: packed parameters.
        h: hydraulic state (NH,).
        q4: boom angle [rad].
        q5: stick angle [rad].
        qd4: boom rate [rad/s].
        qd5: stick rate [rad/s].

    Returns:
        ``(tau4, tau5)`` [N·m].
    """
    out = [0.0, 0.0]
    for j in range(2):
        o = _F0 + j * _NF
        q = q4 if j == 0 else q5
        qd = qd4 if j == 0 else qd5
        length, arm = _geometry(hp, o, q)
        f = _cylinder_force(hp, o, h[3 * j + 1], h[3 * j + 2], length - hp[o + _LRET], arm * qd)
        out[j] = f * arm
    return out[0], out[1]


# --------------------------------------------------------------------------- Python helpers


def holding_pressures(hp: np.ndarray, q4: float, q5: float, tau4: float, tau5: float) -> np.ndarray:
    """Hydraulic state that holds the joints still under given torques, spool centred.

    The loaded chamber balances the torque; the other chamber sits at the holding back-pressure
    (``holding_back_pressure``, the pressure typically left trapped on the unloaded side). Any
    end-stop force at the given pose is accounted for.

    Args:
        hp: packed parameters.
        q4: boom angle [rad].
        q5: stick angle [rad].
        tau4: torque the boom cylinders must apply on q4 [N·m] (the gravity term G4).
        tau5: torque the stick cylinder must apply on q5 [N·m] (G5).

    Returns:
        h (NH,) with ``xv = 0``.

    Raises:
        StateError: a torque needs a chamber pressure above its relief setting.
    """
    h = np.zeros(NH)
    back = hp[_PBACK]
    for j, (q, tau) in enumerate(((q4, tau4), (q5, tau5))):
        o = _F0 + j * _NF
        length, arm = _geometry(hp, o, q)
        aa, ab = hp[o + _AA], hp[o + _AB]
        f = tau / arm - _cylinder_force(hp, o, 0.0, 0.0, length - hp[o + _LRET], 0.0)
        if f >= back * (aa - ab):
            pa, pb = (f + back * ab) / aa, back
        else:
            pa, pb = back, (back * aa - f) / ab
        if max(pa, pb) > hp[o + _PREL]:
            raise StateError(f"holding torque {tau:.4g} N·m on function {j}",
                             f"chamber pressures below relief {hp[o + _PREL]:.4g} Pa",
                             (pa, pb))  # fmt: skip
        h[3 * j + 1], h[3 * j + 2] = pa, pb
    return h


def function_speeds(hp: np.ndarray, q4: float, q5: float) -> np.ndarray:
    """No-load joint speeds at full spool, from the valve flows at steady state.

    For each function and each full command ``u = ±1`` this solves the steady state of the
    model with no external load: chamber pressures where the valve flows equal ``A·ṡ``, and the
    piston speed where the pressure force balances the friction. The speeds vary with the pose
    because the moment arm does.

    Args:
        hp: packed parameters.
        q4: boom angle at which its moment arm is taken [rad].
        q5: stick angle likewise [rad].

    Returns:
        (2, 2) array [rad/s]: rows boom, stick; columns ``u = +1``, ``u = -1``.
    """
    out = np.empty((2, 2))
    for j, q in enumerate((q4, q5)):
        o = _F0 + j * _NF
        arm = _geometry(hp, o, q)[1]
        for col, u in enumerate((1.0, -1.0)):
            y = hp[o + _DIR] * u
            v_max = 2.0 * max(hp[o + _KPA], hp[o + _KPB]) * math.sqrt(hp[_PS]) / hp[o + _AB]
            lo, hi = (0.0, v_max) if y > 0 else (-v_max, 0.0)
            sd = brentq(_steady_force, lo, hi, args=(hp, o, y), xtol=1e-9)
            out[j, col] = sd / arm
    return out


def stroke_limits(hp: np.ndarray, j: int, joint_range: tuple[float, float],
                  slack: float) -> tuple[float, float]:  # fmt: skip
    """The joint angles [rad] at which function ``j``'s piston is ``slack`` [m] beyond a stop.

    Outside them a measured joint angle is impossible: the end-of-stroke cushion would have
    to give way by ``slack``. Sought within 0.5 rad beyond each end of ``joint_range`` (the
    angles the stroke covers); where the piston does not get that far, the 0.5 rad bound.

    Args:
        hp: packed parameters.
        j: function index (0 boom, 1 stick).
        joint_range: (min, max) joint angle the stroke covers [rad].
        slack: piston travel beyond either end stop [m].
    """
    o = _F0 + j * _NF
    stroke = hp[o + _STROKE]

    def beyond(q: float) -> float:  # > 0 past a stop by more than slack
        s = _geometry(hp, o, q)[0] - hp[o + _LRET]
        return max(-s, s - stroke) - slack

    lo, hi = joint_range
    out = []
    for end, far in ((lo, lo - 0.5), (hi, hi + 0.5)):
        out.append(brentq(beyond, end, far, xtol=1e-9) if beyond(far) > 0.0 else far)
    return out[0], out[1]


def _steady_force(sd: float, hp: np.ndarray, o: int, y: float) -> float:
    """Net extension force [N] at piston speed ``sd`` with both chambers in flow balance."""
    pa = brentq(_chamber_mismatch, -1e9, 1e10, args=(hp, o, y, 0, hp[o + _AA] * sd), xtol=1e-3)
    pb = brentq(_chamber_mismatch, -1e9, 1e10, args=(hp, o, y, 1, -hp[o + _AB] * sd), xtol=1e-3)
    return _cylinder_force(hp, o, pa, pb, 0.5 * hp[o + _STROKE], sd)


def _chamber_mismatch(
    p: float, hp: np.ndarray, o: int, y: float, side: int, demand: float
) -> float:
    """Valve inflow into chamber ``side`` (0 cap, 1 rod) at pressure ``p`` minus ``demand``."""
    q_a, q_b, _, _ = _valve_flows(hp, o, y, p, p)
    return (q_a if side == 0 else q_b) - demand


def hydraulic_power(hp: np.ndarray, h: np.ndarray) -> float:
    """Net hydraulic power drawn by both functions: ``P_s·Q_supply − P_t·Q_tank`` [W].

    Args:
        hp: packed parameters.
        h: hydraulic state (NH,).
    """
    total = 0.0
    for j in range(2):
        o = _F0 + j * _NF
        y = hp[o + _DIR] * min(max(h[3 * j], -1.0), 1.0)
        _, _, q_supply, q_tank = _valve_flows(hp, o, y, h[3 * j + 1], h[3 * j + 2])
        total += hp[_PS] * q_supply - hp[_PT] * q_tank
    return total
