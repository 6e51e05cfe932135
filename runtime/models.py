"""Robot models, their low-level controllers f(z, u, t), tracking-error tables γ and motion sets R̂.

Eq. (1) of the paper: a robot in state z, given the straight reference p + u·t, follows f(z, u, t);
γ(z, u) = max_t ‖p + u t − f(z, u, t)‖ is precomputed on a grid, and the motion constraint is a convex
set R̂(z, ε) inscribed in {u : γ(z, u) ≤ ε} (Sect. 5.1). Controllers run in discrete time at
`DT` (a sampled-data controller with the input held between samples); f is that closed loop and γ is
its maximum over the samples of `HORIZON` seconds.

Controllers (parameters in `CONTROLLERS`, limits from stdlib/models.json):

- `lqr_double_integrator` (holonomic): p̈ = a, a = sat_a_max(−K [e; ė]) with the LQR gain of a double
  integrator per axis and saturation of the norm. The error stays on the line of Δ = v₀ − u, so γ
  depends on ‖Δ‖ only: a 1D table, and R̂ is the disc ‖u − v₀‖ ≤ δ(ε) (an inscribed 16-gon).
- `lqr_unicycle` (differential drive, humanoid): x, y, heading θ, forward speed v ∈ [0, v_max]; inputs
  a (|a| ≤ a_max) and turn rate ω (|ω| ≤ ω_max). LQR on the error linearized about the reference
  (along-track: a double integrator; cross-track and heading: ė⊥ = s e_θ, ė_θ = ω, whose LQR gains are
  in closed form). γ depends on (v₀, u in the body frame): a 3D table. R̂ is an IRIS polytope in the
  body frame around the current velocity that excludes every grid cell touching an infeasible grid
  point, for the two grid speeds around v₀ (intersected), rotated into the world.
- `quadrotor_position` (the model of Alonso-Mora et al. 2015 as far as it is stated here): position,
  velocity, and an acceleration that follows the commanded one with the time constant of the
  attitude loop (horizontal: tilt, vertical: thrust), small-angle; LQR per axis on (e, ė, a) with
  per-axis saturation (horizontal ±a_max/√2 so the tilt stays within its limit, vertical ±a_max). The
  axes decouple, so γ ≤ (Σ_k γ_k(Δ_k, a₀_k)²)^½ with γ_k a 2D table per axis type; R̂ is the box of
  Δ = u − v₀ where each γ_k ≤ ε/√3, intersected with the speed limit. While the command stays
  unsaturated the loop is linear, and the interval of each side is also computed exactly from its
  unit responses (`_linear_run`): at small ε the table's grid is too coarse for it.

Every motion set is also intersected with the speed limit ‖u‖ ≤ v_max (an inscribed polygon or
polyhedron). Tables are stored in `data/tracking_errors.json` (rounded up to 0.1 mm, base64 of uint16)
and rebuilt by `python -m rmc.runtime.models`. Between grid points the sets rely on γ being monotone
along each axis of the grid; the guarantee tests check the sets against simulations of f.

The closed loop, and so γ, depends on a model's `Dynamics` only: its controller, its speed and
acceleration limits and, for unicycles, the turn rate of the standard model it was adjusted from
(`model M is a BASE with ...`); not on its name, radius or height. Tables are looked up by dynamics:
a model that changes only the size of its base uses the stored table of the base, one that changes
its limits gets its own, which a controller package carries (`data/models.json`, `package_models`)
and registers when it is loaded (`register_tables`); any other is built once per process.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..stdlib import RobotModel, models
from .integrity import DataError, array, at, choice, number, obj

DT = 0.02                 # control period of every low-level controller (s)
HORIZON = 6.0             # γ is the maximum over this long (all controllers settle well before)
UNIT = 1e-4               # table resolution (m); values are rounded up
DATA = Path(__file__).resolve().parent / "data" / "tracking_errors.json"
TABLES_FORMAT = "rmc-tracking-errors"
PACKAGE_FORMAT = "rmc-models"

CONTROLLERS: dict[str, dict[str, float]] = {
    "lqr_double_integrator": {"q_p": 4.0, "q_v": 1.0, "r": 1.0},
    "lqr_unicycle": {"q_p": 4.0, "q_v": 1.0, "q_y": 4.0, "q_th": 1.0, "r": 1.0},
    "quadrotor_position": {"q_p": 4.0, "q_v": 1.0, "q_a": 0.0, "r": 1.0, "tau_h": 0.15, "tau_v": 0.08},
}
TURN_RATE = {"differential_drive": 2.5, "humanoid": 0.8}      # ω_max (rad/s) of the standard unicycles
DEFAULT_TURN_RATE = 1.0                                       # of a unicycle adjusted from no standard model


def load_models() -> dict[str, RobotModel]:
    """The standard robot models (`rmc.stdlib`), by name."""
    return models()


def model(name: str) -> RobotModel:
    try:
        return models()[name]
    except KeyError:
        raise KeyError(f"no robot model `{name}` (known: {', '.join(sorted(models()))})") from None


@dataclass(frozen=True)
class Dynamics:
    """What a model's closed loop f and its tracking-error table depend on. `turn_rate` (ω_max, rad/s)
    is None for controllers without one."""

    controller: str
    max_speed: float
    max_acceleration: float
    turn_rate: float | None = None


def base_model(m: RobotModel) -> RobotModel | None:
    """The standard model `m` is, or was adjusted from (`RobotModel.adjusted`, also repeatedly); None
    when neither."""
    s = load_models().get(m.base or m.name)
    if s is None or (s.controller, s.dimension) != (m.controller, m.dimension):
        return None
    return s if m.base or s == m else None


@lru_cache(maxsize=256)
def dynamics(m: RobotModel) -> Dynamics:
    """The dynamics of a model: its limits and, for a unicycle, its base's turn rate.

    >>> dynamics(model("humanoid").adjusted("tall", radius=0.3)) == dynamics(model("humanoid"))
    True
    >>> dynamics(model("humanoid").adjusted("quick", max_speed=0.2)).max_speed
    0.2
    """
    turn = None
    if m.controller == "lqr_unicycle":
        base = base_model(m)
        turn = TURN_RATE.get(base.name, DEFAULT_TURN_RATE) if base is not None else DEFAULT_TURN_RATE
    return Dynamics(m.controller, float(m.max_speed), float(m.max_acceleration), turn)


@dataclass(frozen=True)
class State:
    """z: position and velocity; `heading` for unicycles (the velocity is then speed·(cos, sin));
    `acceleration` for quadrotors (the attitude state, as the acceleration it produces)."""

    position: tuple[float, ...]
    velocity: tuple[float, ...]
    heading: float = 0.0
    acceleration: tuple[float, ...] | None = None


# ------------------------------------------------------------------------------- gains

def _di_gains(q_p: float, q_v: float, r: float) -> tuple[float, float]:
    """LQR of ẍ = a with cost ∫ q_p x² + q_v ẋ² + r a²: a = −k_p x − k_v ẋ (closed form)."""
    kp = math.sqrt(q_p / r)
    return kp, math.sqrt(q_v / r + 2 * kp)


@lru_cache(maxsize=8)
def _quad_gains(axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LQR gain K of (e, ė, a) with ȧ = (a_cmd − a)/τ, and the exact discretization (Ad, Bd)."""
    from scipy.linalg import expm, solve_continuous_are

    c = CONTROLLERS["quadrotor_position"]
    tau = c["tau_h"] if axis == "h" else c["tau_v"]
    A = np.array([[0, 1, 0], [0, 0, 1], [0, 0, -1 / tau]])
    B = np.array([[0], [0], [1 / tau]])
    Q = np.diag([c["q_p"], c["q_v"], c["q_a"]])
    R = np.array([[c["r"]]])
    X = solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ X).ravel()
    M = expm(np.block([[A, B], [np.zeros((1, 4))]]) * DT)
    return K, M[:3, :3], M[:3, 3]


# ------------------------------------------------------------------------------- simulations

def simulate(m: RobotModel, z: State, u: Any, duration: float = HORIZON) -> np.ndarray:
    """f(z, u, t) at t = 0, DT, 2 DT, … ≤ duration: the positions (k, n) of the closed loop."""
    u = np.asarray(u, dtype=float)
    p0 = np.asarray(z.position, dtype=float)
    steps = int(round(duration / DT))
    if m.controller == "lqr_double_integrator":
        e = _sim_di(m, (np.asarray(z.velocity, dtype=float) - u)[None], steps)[0]
    elif m.controller == "lqr_unicycle":
        v0 = float(np.linalg.norm(z.velocity))
        R = _rot(z.heading)
        e = _sim_unicycle(dynamics(m), np.array([v0]), (R.T @ u)[None], steps)[0] @ R.T
    elif m.controller == "quadrotor_position":
        a0 = np.zeros(3) if z.acceleration is None else np.asarray(z.acceleration, dtype=float)
        dv = np.asarray(z.velocity, dtype=float) - u
        e = np.stack([_sim_quad(m, "h" if k < 2 else "v", dv[k:k + 1], a0[k:k + 1], steps)[0]
                      for k in range(3)], axis=1)
    else:
        raise ValueError(f"unknown controller `{m.controller}`")
    t = np.arange(steps + 1)[:, None] * DT
    return p0 + u * t + e


def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def _sim_di(m: RobotModel | Dynamics, dv: np.ndarray, steps: int, final: list | None = None) -> np.ndarray:
    """Tracking errors (B, steps+1, n) of the LQR double integrator from e = 0, ė = dv."""
    kp, kv = _di_gains(**CONTROLLERS["lqr_double_integrator"])
    e = np.zeros_like(dv)
    ed = dv.copy()
    out = [e.copy()]
    for _ in range(steps):
        a = -kp * e - kv * ed
        na = np.linalg.norm(a, axis=1, keepdims=True)
        a = a * np.minimum(1.0, m.max_acceleration / np.maximum(na, 1e-300))
        e = e + ed * DT + 0.5 * a * DT * DT              # exact for the held input
        ed = ed + a * DT
        out.append(e.copy())
    if final is not None:
        final.append(ed)
    return np.stack(out, axis=1)


def _sim_unicycle(m: Dynamics, v0: np.ndarray, ub: np.ndarray, steps: int,
                  final: list | None = None) -> np.ndarray:
    """Errors (B, steps+1, 2) in the initial body frame; robot at the origin heading +x, speed v0,
    reference u_b·t (body frame). Integration: exact arcs for the held (a, ω) are approximated by
    midpoint steps at DT/4."""
    c = CONTROLLERS["lqr_unicycle"]
    k1, k2 = _di_gains(c["q_p"], c["q_v"], c["r"])
    ky = math.sqrt(c["q_y"] / c["r"])
    wmax = m.turn_rate
    s = np.linalg.norm(ub, axis=1)
    thr = np.where(s > 1e-9, np.arctan2(ub[:, 1], ub[:, 0]), 0.0)
    kth = np.sqrt(c["q_th"] / c["r"] + 2 * s * ky)
    cr, sr = np.cos(thr), np.sin(thr)
    x = np.zeros(len(v0))
    y = np.zeros(len(v0))
    th = np.zeros(len(v0))
    v = v0.astype(float).copy()
    out = [np.zeros((len(v0), 2))]
    sub = 4
    h = DT / sub
    for k in range(steps):
        t = k * DT
        ex, ey = x - ub[:, 0] * t, y - ub[:, 1] * t
        e_par = cr * ex + sr * ey
        e_perp = -sr * ex + cr * ey
        e_th = np.angle(np.exp(1j * (th - thr)))
        a = np.clip(-k1 * e_par - k2 * (v * np.cos(e_th) - s), -m.max_acceleration, m.max_acceleration)
        w = np.clip(-ky * e_perp - kth * e_th, -wmax, wmax)
        for _ in range(sub):
            vm = np.clip(v + 0.5 * h * a, 0.0, m.max_speed)
            thm = th + 0.5 * h * w
            x = x + h * vm * np.cos(thm)
            y = y + h * vm * np.sin(thm)
            th = th + h * w
            v = np.clip(v + h * a, 0.0, m.max_speed)
        t1 = (k + 1) * DT
        out.append(np.column_stack([x - ub[:, 0] * t1, y - ub[:, 1] * t1]))
    if final is not None:
        final.append((th, v))
    return np.stack(out, axis=1)


def _sim_quad(m: RobotModel | Dynamics, axis: str, dv: np.ndarray, a0: np.ndarray, steps: int,
              final: list | None = None) -> np.ndarray:
    """Errors (B, steps+1) of one quadrotor axis from e = 0, ė = dv, a = a0."""
    K, Ad, Bd = _quad_gains(axis)
    lim = m.max_acceleration / math.sqrt(2) if axis == "h" else m.max_acceleration
    X = np.column_stack([np.zeros_like(dv), dv, a0])
    out = [X[:, 0].copy()]
    for _ in range(steps):
        cmd = np.clip(-X @ K, -lim, lim)
        X = X @ Ad.T + cmd[:, None] * Bd[None, :]
        out.append(X[:, 0].copy())
    if final is not None:
        final.append(X)
    return np.stack(out, axis=1)


def advance(m: RobotModel, z: State, u: Any, duration: float,
            heading: float | None = None) -> tuple[State, np.ndarray]:
    """The state after following the reference p + u t for `duration` (a multiple of DT), and the
    positions on the way (as `simulate`). `heading` (unicycles only, with u = 0): turn in place
    toward that heading instead (`turn_in_place`)."""
    u = np.asarray(u, dtype=float)
    p0 = np.asarray(z.position, dtype=float)
    steps = int(round(duration / DT))
    if heading is not None and m.controller == "lqr_unicycle":
        return turn_in_place(dynamics(m), z, heading, steps)
    t = np.arange(steps + 1)[:, None] * DT
    fin: list = []
    if m.controller == "lqr_double_integrator":
        e = _sim_di(m, (np.asarray(z.velocity, dtype=float) - u)[None], steps, fin)[0]
        P = p0 + u * t + e
        return State(tuple(P[-1]), tuple(u + fin[0][0])), P
    if m.controller == "lqr_unicycle":
        v0 = float(np.linalg.norm(z.velocity))
        R = _rot(z.heading)
        e = _sim_unicycle(dynamics(m), np.array([v0]), (R.T @ u)[None], steps, fin)[0] @ R.T
        P = p0 + u * t + e
        th = z.heading + float(fin[0][0][0])
        v = float(fin[0][1][0])
        return State(tuple(P[-1]), (v * math.cos(th), v * math.sin(th)), th), P
    a0 = np.zeros(3) if z.acceleration is None else np.asarray(z.acceleration, dtype=float)
    dv = np.asarray(z.velocity, dtype=float) - u
    cols = []
    for k in range(3):
        cols.append(_sim_quad(m, "h" if k < 2 else "v", dv[k:k + 1], a0[k:k + 1], steps, fin)[0])
    P = p0 + u * t + np.stack(cols, axis=1)
    vel = tuple(float(u[k] + fin[k][0, 1]) for k in range(3))
    acc = tuple(float(fin[k][0, 2]) for k in range(3))
    return State(tuple(P[-1]), vel, 0.0, acc), P


def turn_in_place(d: Dynamics, z: State, heading: float, steps: int) -> tuple[State, np.ndarray]:
    """A unicycle's turn on the spot toward `heading`: the forward speed brakes at a_max (the planner
    asks for a turn only once the robot is at rest) while the turn rate, saturated at ω_max, closes the
    heading error without overshoot. A disc turning on the spot keeps its footprint: this is the
    passive-safe move of a unicycle whose current heading admits no reference of Eq. (7)."""
    x, y = (float(c) for c in z.position)
    th = float(z.heading)
    v = float(np.linalg.norm(z.velocity))
    out = [(x, y)]
    for _ in range(steps):
        err = math.remainder(heading - th, 2 * math.pi)
        w = max(-d.turn_rate, min(d.turn_rate, err / DT))
        v_next = max(0.0, v - d.max_acceleration * DT)
        vm, thm = 0.5 * (v + v_next), th + 0.5 * DT * w
        x, y = x + DT * vm * math.cos(thm), y + DT * vm * math.sin(thm)
        th, v = th + DT * w, v_next
        out.append((x, y))
    return State((x, y), (v * math.cos(th), v * math.sin(th)), th), np.array(out)


def tracking_error(m: RobotModel, z: State, u: Any, duration: float = HORIZON) -> float:
    """γ(z, u) by simulation (Eq. (1))."""
    P = simulate(m, z, u, duration)
    t = np.arange(len(P))[:, None] * DT
    return float(np.max(np.linalg.norm(P - (np.asarray(z.position) + np.asarray(u) * t), axis=1)))


# ------------------------------------------------------------------------------- tables

def _grids(d: Dynamics) -> dict[str, np.ndarray]:
    v = d.max_speed
    if d.controller == "lqr_double_integrator":
        return {"dv": np.linspace(0.0, 2 * v, 81)}
    if d.controller == "lqr_unicycle":
        return {"v0": np.linspace(0.0, v, 6), "u": np.linspace(-v, v, 33)}
    return {"dv": np.linspace(-2 * v, 2 * v, 121), "a0": np.linspace(-d.max_acceleration, d.max_acceleration, 49)}


def _gamma_shapes(d: Dynamics) -> dict[str, tuple[int, ...]]:
    g = _grids(d)
    if d.controller == "lqr_double_integrator":
        return {"gamma": (len(g["dv"]),)}
    if d.controller == "lqr_unicycle":
        return {"gamma": (len(g["v0"]), len(g["u"]), len(g["u"]))}
    return {"gamma_h": (len(g["dv"]), len(g["a0"])), "gamma_v": (len(g["dv"]), len(g["a0"]))}


def build_table(m: RobotModel | Dynamics) -> dict[str, np.ndarray]:
    """γ on the model's grid (see the module docstring for the grid's coordinates)."""
    d = m if isinstance(m, Dynamics) else dynamics(m)
    steps = int(round(HORIZON / DT))
    g = _grids(d)
    if d.controller == "lqr_double_integrator":
        dv = np.column_stack([g["dv"], np.zeros_like(g["dv"])])
        E = _sim_di(d, dv, steps)
        return {**g, "gamma": np.linalg.norm(E, axis=2).max(axis=1)}
    if d.controller == "lqr_unicycle":
        V0, UX, UY = np.meshgrid(g["v0"], g["u"], g["u"], indexing="ij")
        E = _sim_unicycle(d, V0.ravel(), np.column_stack([UX.ravel(), UY.ravel()]), steps)
        return {**g, "gamma": np.linalg.norm(E, axis=2).max(axis=1).reshape(V0.shape)}
    out = dict(g)
    DV, A0 = np.meshgrid(g["dv"], g["a0"], indexing="ij")
    for axis in ("h", "v"):
        E = _sim_quad(d, axis, DV.ravel(), A0.ravel(), steps)
        out[f"gamma_{axis}"] = np.abs(E).max(axis=1).reshape(DV.shape)
    return out


def _encode(a: np.ndarray) -> str:
    q = np.minimum(np.ceil(a / UNIT - 1e-9), 65535).astype("<u2")
    return base64.b64encode(q.tobytes()).decode("ascii")


def _decode(text: str, shape: tuple[int, ...]) -> np.ndarray:
    q = np.frombuffer(base64.b64decode(text), dtype="<u2").reshape(shape)
    return np.where(q == 65535, np.inf, q * UNIT)


def encode_table(controller: str, t: dict[str, np.ndarray]) -> dict[str, Any]:
    """The stored form of a table (`data/tracking_errors.json`): grids as lists, γ rounded up to
    `UNIT` as base64 of uint16 (65535 for γ beyond the range: infinite)."""
    entry: dict[str, Any] = {"controller": controller}
    for k, a in t.items():
        if k.startswith("gamma"):
            entry[k] = {"shape": list(a.shape), "data": _encode(a)}
        else:
            entry[k] = [round(float(x), 12) for x in a]
    return entry


def decode_table(entry: dict[str, Any]) -> dict[str, np.ndarray]:
    return {k: (_decode(v["data"], tuple(v["shape"])) if isinstance(v, dict) else np.array(v))
            for k, v in entry.items() if k != "controller"}


def dump_tables() -> str:
    """The stored tables of every stdlib model, as deterministic JSON text."""
    doc: dict[str, Any] = {"format": TABLES_FORMAT, "version": 1, "dt": DT, "horizon": HORIZON,
                           "unit": UNIT, "models": {}}
    for name, m in sorted(load_models().items()):
        doc["models"][name] = encode_table(m.controller, build_table(m))
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


@lru_cache(maxsize=1)
def _stored() -> dict[str, Any]:
    return json.loads(DATA.read_text(encoding="utf-8"))["models"]


@lru_cache(maxsize=16)
def table(name: str) -> dict[str, np.ndarray]:
    """The stored table of the standard model `name` (rounded up to `UNIT`)."""
    return decode_table(_stored()[name])


# tables by the dynamics they are for (never by a model's name: a mission's model may share its name
# with a standard model, and two packages' models their names): those packages registered, and
# those built (or taken from a faster standard model, see `_stock_with`) in this process
_REGISTERED: dict[Dynamics, dict[str, np.ndarray]] = {}
_BUILT: dict[Dynamics, dict[str, np.ndarray]] = {}


def _stock_with(d: Dynamics, exact: bool = True) -> RobotModel | None:
    """A standard model whose stored table serves dynamics `d`: the same dynamics or, unless `exact`,
    for controllers whose closed loop ignores the speed limit (double integrator, quadrotor), the
    same acceleration and a speed limit at least as high (its grid covers the slower velocities)."""
    stock = sorted(load_models().values(), key=lambda s: s.name)
    for s in stock:
        if dynamics(s) == d:
            return s
    if not exact and d.controller in ("lqr_double_integrator", "quadrotor_position"):
        for s in stock:
            e = dynamics(s)
            if (e.controller, e.max_acceleration) == (d.controller, d.max_acceleration) and e.max_speed >= d.max_speed:
                return s
    return None


def table_of(m: RobotModel | Dynamics) -> dict[str, np.ndarray]:
    """The tracking-error table for a model's dynamics: the one its package registered, the stored
    one of a standard model, or one built once per process."""
    d = m if isinstance(m, Dynamics) else dynamics(m)
    if d in _REGISTERED:
        return _REGISTERED[d]
    s = _stock_with(d)
    if s is not None:
        return table(s.name)
    if d not in _BUILT:
        s = _stock_with(d, exact=False)
        _BUILT[d] = table(s.name) if s is not None else decode_table(encode_table(d.controller, build_table(d)))
    return _BUILT[d]


def needs_own_table(m: RobotModel) -> bool:
    """Whether no stored table of a standard model has the dynamics of `m`."""
    return _stock_with(dynamics(m)) is None


def package_models(robot_models: Iterable[RobotModel]) -> str:
    """`data/models.json` of a package: per model (by name), its dynamics and, when no standard model
    has them, its table (the encoding of `data/tracking_errors.json`); deterministic JSON text."""
    doc: dict[str, Any] = {"format": PACKAGE_FORMAT, "version": 1, "dt": DT, "horizon": HORIZON, "unit": UNIT,
                           "models": {}}
    distinct = sorted(set(robot_models), key=lambda m: m.name)
    assert len({m.name for m in distinct}) == len(distinct), "one name for two models in a mission"
    for m in distinct:
        d = dynamics(m)
        doc["models"][m.name] = {"dynamics": asdict(d),
                                 "table": encode_table(d.controller, build_table(d)) if needs_own_table(m) else None}
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


def load_package_models(doc: Any, robot_models: Iterable[RobotModel]) -> dict[Dynamics, dict[str, np.ndarray]]:
    """The tables of a package's `data/models.json` for its robots' models, every field checked
    against what this runtime computes (dynamics, grids, sizes; `integrity.DataError` otherwise).
    Register them with `register_tables`."""
    obj(doc, "", ("format", "version", "dt", "horizon", "unit", "models"))
    if doc["format"] != PACKAGE_FORMAT or doc["version"] != 1:
        raise DataError(f"not an {PACKAGE_FORMAT} version 1 document")
    for key, ours in (("dt", DT), ("horizon", HORIZON), ("unit", UNIT)):
        if number(doc[key], key) != ours:
            raise DataError(f"`{key}` = {doc[key]!r}: this runtime's tables have {key} {ours}")
    entries = obj(doc["models"], "models")
    out: dict[Dynamics, dict[str, np.ndarray]] = {}
    for m in sorted(set(robot_models), key=lambda m: m.name):
        where = at("models", m.name)
        if m.name not in entries:
            raise DataError(f"`{where}` is missing (a robot of the package has model `{m.name}`)")
        entry = obj(entries[m.name], where, ("dynamics", "table"))
        d = dynamics(m)
        got = obj(entry["dynamics"], at(where, "dynamics"), tuple(asdict(d)))
        for key, value in asdict(d).items():
            if got[key] != value:
                raise DataError(f"`{at(at(where, 'dynamics'), key)}` = {got[key]!r}, but model `{m.name}` "
                                f"has {value!r}")
        if entry["table"] is None:
            if needs_own_table(m):
                raise DataError(f"`{at(where, 'table')}` is null, but no standard model has the dynamics of `{m.name}`")
            continue
        if not needs_own_table(m):
            raise DataError(f"`{at(where, 'table')}`: model `{m.name}` has the dynamics of a standard model, "
                            "whose stored table it must use")
        here = at(where, "table")
        shapes = _gamma_shapes(d)
        grids = _grids(d)
        t = obj(entry["table"], here, ("controller", *grids, *shapes))
        choice(t["controller"], at(here, "controller"), (d.controller,))
        decoded: dict[str, np.ndarray] = {}
        for key, grid in grids.items():
            values = [number(x, at(at(here, key), i)) for i, x in enumerate(array(t[key], at(here, key), len(grid)))]
            if not np.allclose(values, grid, rtol=0, atol=1e-9):
                raise DataError(f"`{at(here, key)}` is not the grid of model `{m.name}`")
            decoded[key] = np.array(values)
        for key, shape in shapes.items():
            g = obj(t[key], at(here, key), ("shape", "data"))
            if g["shape"] != list(shape):
                raise DataError(f"`{at(at(here, key), 'shape')}` = {g['shape']!r}, not {list(shape)}")
            nbytes = 2 * int(np.prod(shape))
            data = g["data"]
            if not isinstance(data, str) or len(data) != 4 * ((nbytes + 2) // 3):
                raise DataError(f"`{at(at(here, key), 'data')}` is not base64 of {nbytes} bytes")
            try:
                decoded[key] = _decode(data, shape)
            except ValueError:
                raise DataError(f"`{at(at(here, key), 'data')}` is not base64 of {nbytes} bytes") from None
        out[d] = decoded
    return out


def register_tables(tables: dict[Dynamics, dict[str, np.ndarray]]) -> None:
    """Use these tables for their dynamics from now on (a table already in use for the same dynamics
    stays, when the two agree up to rounding; ValueError otherwise)."""
    for d, t in tables.items():
        current = _REGISTERED.get(d)
        if current is None:
            _REGISTERED[d] = t
            continue
        for key, a in t.items():
            b = current[key]
            finite = np.isfinite(a) & np.isfinite(b)
            if a.shape != b.shape or not np.array_equal(np.isfinite(a), np.isfinite(b)) or \
                    np.any(np.abs(a[finite] - b[finite]) > 1.5 * UNIT):
                raise ValueError(f"the tracking-error table for {d} differs from the one already in use")


# ------------------------------------------------------------------------------- motion sets

@lru_cache(maxsize=4)
def _ball_normals(n: int, sides: int = 16) -> tuple[np.ndarray, float]:
    """Unit normals N and the factor κ such that {x : N x ≤ κ ρ} lies inside the ball of radius ρ."""
    if n == 2:
        a = 2 * math.pi * np.arange(sides) / sides
        return np.column_stack([np.cos(a), np.sin(a)]), math.cos(math.pi / sides)
    import itertools

    from scipy.spatial import HalfspaceIntersection

    N = np.array([d for d in itertools.product((-1, 0, 1), repeat=3) if any(d)], dtype=float)
    N /= np.linalg.norm(N, axis=1)[:, None]
    hs = HalfspaceIntersection(np.hstack([N, -np.ones((len(N), 1))]), np.zeros(3))
    return N, 1.0 / float(np.max(np.linalg.norm(hs.intersections, axis=1)))


def ball_rows(center: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """An inscribed polytope of the ball, as rows G u ≤ h."""
    N, kappa = _ball_normals(center.size)
    return N, N @ center + kappa * radius


@dataclass(frozen=True, eq=False)
class MotionSet:
    """R̂(z, ε) ∩ {‖u‖ ≤ v_max} as rows G u ≤ h (empty when G has no rows... never: the speed rows
    are always there). `empty` when no reference velocity keeps the error within ε."""

    G: np.ndarray
    h: np.ndarray
    empty: bool = False


def motion_set(m: RobotModel, z: State, epsilon: float) -> MotionSet:
    """The motion constraint of Sect. 5.1 for state z and tracking bound ε."""
    n = m.dimension
    Gs, hs = ball_rows(np.zeros(n), m.max_speed)
    v0 = np.asarray(z.velocity, dtype=float)
    d = dynamics(m)
    t = table_of(d)
    if m.controller == "lqr_double_integrator":
        ok = t["gamma"] <= epsilon
        run = int(np.argmin(ok)) if not ok.all() else len(ok)
        if run == 0:
            return MotionSet(Gs, hs, True)
        Gm, hm = ball_rows(v0, float(t["dv"][run - 1]))
        return MotionSet(np.vstack([Gm, Gs]), np.concatenate([hm, hs]))
    if m.controller == "lqr_unicycle":
        R = _rot(z.heading)
        Gb, hb = [], []
        for k in _bracket(t["v0"], float(np.linalg.norm(v0))):
            P = _unicycle_body_set(d, k, round(float(epsilon), 9))
            if P is None:
                return MotionSet(Gs, hs, True)
            Gb.append(P[0])
            hb.append(P[1])
        Gw = np.vstack(Gb) @ R.T                         # body u_b = Rᵀ u
        return MotionSet(np.vstack([Gw, Gs]), np.concatenate(hb + [hs]))
    # quadrotor: a box in Δ = u − v0 from the per-axis tables
    a0 = np.zeros(3) if z.acceleration is None else np.asarray(z.acceleration, dtype=float)
    budget = epsilon / math.sqrt(3)
    lo, hi = np.zeros(3), np.zeros(3)
    for k in range(3):
        axis = "h" if k < 2 else "v"
        row = _row_bound(t[f"gamma_{axis}"], t["a0"], float(a0[k]))
        interval = _union(_feasible_run(t["dv"], row, budget), _linear_run(m, axis, float(a0[k]), budget))
        if interval is None:
            return MotionSet(Gs, hs, True)
        # the table is in Δ = v0 − u; u − v0 = −Δ
        lo[k], hi[k] = -interval[1], -interval[0]
    G = np.vstack([np.eye(3), -np.eye(3)])
    h = np.concatenate([v0 + hi, -(v0 + lo)])
    return MotionSet(np.vstack([G, Gs]), np.concatenate([h, hs]))


def tracks_within(m: RobotModel, z: State, u: Any, epsilon: float) -> bool:
    """Whether the straight reference `u` keeps a unicycle's tracking error within ε, read off its
    table: γ on the grid cell around (|v₀|, u in the body frame) is bounded by the cell's corners (γ
    monotone along each axis, as the motion sets assume). A point test, for references the convex
    motion set leaves out: near rest its polytope around (v₀, 0) keeps clear of the infeasible
    points beside u = 0, so it holds no slower reference than about half the first grid speed."""
    assert m.controller == "lqr_unicycle", "a point test of the unicycles' table"
    t = table_of(dynamics(m))
    body = _rot(z.heading).T @ np.asarray(u, dtype=float)

    def around(grid: np.ndarray, x: float) -> list[int] | None:
        return None if x < grid[0] - 1e-12 or x > grid[-1] + 1e-12 else _bracket(grid, x)

    cells = (around(t["v0"], float(np.linalg.norm(z.velocity))), around(t["u"], float(body[0])),
             around(t["u"], float(body[1])))
    if any(c is None for c in cells):
        return False
    return bool(t["gamma"][np.ix_(*cells)].max() <= epsilon)


def _bracket(grid: np.ndarray, x: float) -> list[int]:
    """The indices of the grid points around x (one when x is on one or beyond the ends)."""
    i = int(np.clip(np.searchsorted(grid, x, side="right") - 1, 0, len(grid) - 1))
    return [i] if grid[i] == x or i == len(grid) - 1 else [i, i + 1]


@lru_cache(maxsize=8)
def _quad_responses(axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The unsaturated closed loop of one quadrotor axis is linear in its initial state: over the
    samples of `HORIZON`, the error is Δ f₁ + a₀ f₂ and the commanded acceleration Δ c₁ + a₀ c₂ for
    ė(0) = Δ, a(0) = a₀. Returns (f₁, f₂, c₁, c₂)."""
    K, Ad, Bd = _quad_gains(axis)
    steps = int(round(HORIZON / DT))
    X = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])   # the two unit initial states
    f, c = [X[:, 0].copy()], []
    for _ in range(steps):
        cmd = -X @ K
        c.append(cmd)
        X = X @ Ad.T + cmd[:, None] * Bd[None, :]
        f.append(X[:, 0].copy())
    F, Cm = np.array(f), np.array(c)
    return F[:, 0], F[:, 1], Cm[:, 0], Cm[:, 1]


def _linear_run(m: RobotModel, axis: str, a: float, eps: float) -> tuple[float, float] | None:
    """The exact interval of Δ = v₀ − u with |error| ≤ eps at every sample while the command stays
    unsaturated (so that the closed loop is the linear one of `_quad_responses`), slightly shrunk;
    None if empty. Where the tables' grid is coarse against ε (small ε), this is what keeps the box
    from collapsing onto v₀."""
    f1, f2, c1, c2 = _quad_responses(axis)
    lim = m.max_acceleration / math.sqrt(2) if axis == "h" else m.max_acceleration
    lo, hi = -math.inf, math.inf
    for g1, g2, bound in ((f1, f2, eps), (c1, c2, lim)):
        # |Δ g₁ + a g₂| ≤ bound at every sample: an interval of Δ per sample with g₁ ≠ 0
        off = a * g2
        nz = np.abs(g1) > 1e-12
        if np.any(np.abs(off[~nz]) > bound):
            return None
        e1 = (-bound - off[nz]) / g1[nz]
        e2 = (bound - off[nz]) / g1[nz]
        lo = max(lo, float(np.max(np.minimum(e1, e2))))
        hi = min(hi, float(np.min(np.maximum(e1, e2))))
    shrink = 1e-6 * (hi - lo)
    return (lo + shrink, hi - shrink) if hi - lo > 2 * shrink and hi > lo else None


def _union(a: tuple[float, float] | None, b: tuple[float, float] | None) -> tuple[float, float] | None:
    """The union of two intervals of feasible Δ when it is an interval, else the wider one."""
    if a is None or b is None:
        return a if b is None else b
    if a[0] <= b[1] and b[0] <= a[1]:
        return min(a[0], b[0]), max(a[1], b[1])
    return a if a[1] - a[0] >= b[1] - b[0] else b


def _row_bound(gam: np.ndarray, grid: np.ndarray, a: float) -> np.ndarray:
    """γ over Δ for an initial acceleration `a` between grid rows: the larger of the two rows."""
    if a <= grid[0]:
        return gam[:, 0] if a == grid[0] else np.full(len(gam), np.inf)
    if a >= grid[-1]:
        return gam[:, -1] if a == grid[-1] else np.full(len(gam), np.inf)
    j = int(np.searchsorted(grid, a, side="right") - 1)
    if grid[j] == a:
        return gam[:, j]
    return np.maximum(gam[:, j], gam[:, min(j + 1, len(grid) - 1)])


def _feasible_run(x: np.ndarray, row: np.ndarray, eps: float) -> tuple[float, float] | None:
    """The run of consecutive grid points around the row's minimum where γ ≤ eps, as [x_lo, x_hi]."""
    j = int(np.argmin(row))
    if row[j] > eps:
        return None
    lo = j
    while lo > 0 and row[lo - 1] <= eps:
        lo -= 1
    hi = j
    while hi < len(row) - 1 and row[hi + 1] <= eps:
        hi += 1
    return float(x[lo]), float(x[hi])


@lru_cache(maxsize=256)
def _unicycle_body_set(d: Dynamics, k: int, epsilon: float) -> tuple[np.ndarray, np.ndarray] | None:
    """R̂ in the body frame for grid speed v0[k]: an IRIS polytope around (v0, 0) excluding the closed
    cell (half-width one grid step, less 0.1 %) of every grid point with γ > ε. None if (v0, 0) is infeasible."""
    from .geometry import Box, vertices
    from .iris import free_polytope

    t = table_of(d)
    u = t["u"]
    h = float(u[1] - u[0])
    gam = t["gamma"][k]
    bad = gam > epsilon
    # only infeasible points next to a feasible one can shape the region
    pad = np.pad(~bad, 1, constant_values=False)
    near = (pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
            | pad[:-2, :-2] | pad[2:, 2:] | pad[:-2, 2:] | pad[2:, :-2])
    ii, jj = np.nonzero(bad & near)
    w = h * (1 - 1e-3)                                   # leaves the feasible grid point itself outside
    obstacles = [vertices(Box((u[a] - w, u[b] - w), (u[a] + w, u[b] + w))) for a, b in zip(ii, jj)]
    lim = float(u[-1])
    bounds = (np.vstack([np.eye(2), -np.eye(2)]), np.full(4, lim))
    seed = np.array([t["v0"][k], 0.0])
    seed[0] = min(seed[0], lim - 1e-9)
    try:
        P = free_polytope(obstacles, bounds, seed)
    except ValueError:
        return None
    return P.A, P.b


if __name__ == "__main__":
    DATA.parent.mkdir(parents=True, exist_ok=True)
    DATA.write_text(dump_tables(), encoding="utf-8")
    print(f"wrote {DATA}")
