"""The flying ALEX: the constrained mechanism with its aerodynamics (C++,
evaluated inside the DAE residual: monolithic coupling, no exchange lag),
the process-side effects of the effect library switched on as branches of
the model, trim and flight simulation.

Effects change the model file before it is loaded (data, not code paths),
each by the patch beside its entry in data/effects.toml: its parameter
values, an element or the actuator stage switched on, or for
line_elasticity a slide joint inserted in each riser. Switched off, each is
exactly the nominal model.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..config import DATA_DIR
from .effects import Effect, process_effects
from ..keys import read_toml
from .model import ModelFileError
from .system import SystemDescription, load_system

GUSTS = ("gust_u", "gust_v", "gust_w")


@dataclass
class TrimState:
    q: np.ndarray
    v: np.ndarray
    airspeed: float
    horizontal_speed: float
    sink_rate: float
    glide_ratio: float
    alpha: float
    relative_position: np.ndarray   # canopy CG in capsule axes
    delta_l: float = 0.0
    delta_r: float = 0.0


def apply_process_effects(raw: dict, effects) -> dict:
    """The model file with the process effects among ``effects`` switched on (a copy): each by
    its patch in data/effects.toml; measurement effects are the sensors' and passed by."""
    raw = copy.deepcopy(raw)
    params = raw.setdefault("parameters", {})
    for e in process_effects(effects):
        patch = e.patch
        unknown = set(patch) - {"set", "insert", "gusts"}
        if unknown:
            raise ValueError(f"data/effects.toml: [{e.name}] patch: unknown key(s) {', '.join(sorted(unknown))}")
        if patch.get("gusts"):
            continue   # the gust inputs carry it (Flight.gusts)
        for k, v in e.params.items():
            key = f"{e.name}.{k}"
            if "insert" not in patch and key not in params:
                raise ValueError(f"effect '{e.name}': the model file has no parameter '{key}'")
            params[key] = v
        for path, value in patch.get("set", {}).items():
            _set_path(raw, path, value, e.name)
        if "insert" in patch:
            if patch["insert"] not in INSERTS:
                raise ValueError(f"data/effects.toml: [{e.name}] patch: unknown insert '{patch['insert']}' "
                                 f"(known: {', '.join(INSERTS)})")
            INSERTS[patch["insert"]](raw)
    return raw


def _set_path(raw: dict, path: str, value, effect: str) -> None:
    """raw at the dotted path = value; in an array of tables the next part names the entry."""
    *parents, last = path.split(".")
    node = raw
    for part in parents:
        if isinstance(node, list):
            node = next((x for x in node if isinstance(x, dict) and x.get("name") == part), None)
        else:
            node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            raise ValueError(f"effect '{effect}': the model file has no '{path}' (its patch in data/effects.toml)")
    if not isinstance(node, dict):
        raise ValueError(f"effect '{effect}': the model file has no '{path}' (its patch in data/effects.toml)")
    node[last] = value


def _insert_riser_slides(raw: dict) -> None:
    """Riser plus line stretch: a slide joint along each riser below R1's riser
    end, carrying the line triangle, with an axial spring-damper (stiffness and damping:
    the effect's parameters, already in the model file's [parameters])."""
    bodies = raw["body"]
    for side in ("l", "r"):
        lines = next(b for b in bodies if b["name"] == f"lines_{side}")
        riser = next(b for b in bodies if b["name"] == f"riser_{side}")
        slide = dict(name=f"stretch_{side}", parent=riser["name"], joint="prismatic", axis=[0.0, 0.0, -1.0],
                     origin=lines["origin"], mass=0.01, inertia=[1e-5, 1e-5, 1e-5])
        bodies.insert(bodies.index(lines), slide)
        lines["parent"] = slide["name"]
        raw["force"].append(dict(type="joint_spring_damper", joints=[slide["name"]], stiffness="line_elasticity.k_n_per_m",
                                 damping="line_elasticity.c_ns_per_m"))


# The structural patches that data/effects.toml names by `insert`.
INSERTS = {"riser_slides": _insert_riser_slides}


class Flight:
    """ALEX in flight: build with effects and parameter overrides, trim, simulate."""

    def __init__(self, description: SystemDescription, system: _core.System, effects: list[Effect], params: dict):
        self.description = description
        self.system = system
        self.effects = list(effects)   # the process effects switched on
        self._overrides = dict(params)
        self.stroke_limits = None   # (min, max) [m] of delta_l, delta_r: the model file's [actuator] stroke_m

    @classmethod
    def build(cls, effects=(), params: dict | None = None, rigid: bool = False, model_file=None) -> "Flight":
        effects = process_effects(effects)   # measurement effects are the sensors'
        path = DATA_DIR / "alex.toml" if model_file is None else model_file   # '' is a bad name, not the default
        raw = path if isinstance(path, dict) else read_toml(path, ModelFileError, "model file")
        desc = load_system(apply_process_effects(raw, effects), str(path))
        params = dict(params or {})
        for name in params:
            desc.system.parameter_index(name)   # unknown names raise, naming them
        system = desc.system
        flight = cls(desc, system, effects, params)
        limits = raw.get("actuator", {}).get("stroke_m")
        flight.stroke_limits = None if limits is None else (float(limits[0]), float(limits[1]))
        if rigid:
            flight.system = _core.lock_relative_motion(system, _core.neutral(system.model))
        return flight

    # Parameters ---------------------------------------------------------
    @property
    def parameters(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.system.parameter_names, self.parameter_vector())}

    @property
    def lateral_parameters(self) -> list[str]:
        return list(self.description.groups["lateral"])

    def parameter_vector(self, overrides: dict | None = None) -> np.ndarray:
        """The model's values with the flight's overrides, then these (the rigid system has the same parameters)."""
        return self.description.parameter_vector({**self._overrides, **(overrides or {})})

    @property
    def is_rigid(self) -> bool:
        return self.system.model.nv == 6

    # Inputs -------------------------------------------------------------
    def input_table(self, t, delta_l, delta_r, gusts=None) -> _core.InputTable:
        t = np.asarray(t, float)
        for name, stroke in (("delta_l", delta_l), ("delta_r", delta_r)):
            self._check_stroke(name, t, np.broadcast_to(np.asarray(stroke, float), t.shape))
        u = np.zeros((len(t), len(self.system.input_names)))
        names = list(self.system.input_names)
        u[:, names.index("delta_l")] = delta_l
        u[:, names.index("delta_r")] = delta_r
        if gusts is not None:
            for k, g in enumerate(GUSTS):
                u[:, names.index(g)] = gusts[:, k]
        # Held beyond the end, so the integrator may step past the last output.
        return _core.InputTable(names, np.append(t, t[-1] + 1e3), np.vstack([u, u[-1]]))

    def _check_stroke(self, name, t, stroke):
        """Beyond its travel the line tension keeps growing with the stroke: a 100 m stroke flies
        at accelerations of 10^4 m/s^2 instead of failing. (NaN and inf the input table refuses.)"""
        if self.stroke_limits is None:
            return
        lo, hi = self.stroke_limits
        outside = np.flatnonzero((stroke < lo) | (stroke > hi))
        if outside.size:
            k = outside[0]
            raise ValueError(f"input {name} = {stroke[k]:g} m at t = {t[k]:g} s is outside the actuator's stroke "
                             f"range [{lo:g}, {hi:g}] m ([actuator] stroke_m of the model file)")

    def gusts(self, t, trim: TrimState, seed: int) -> np.ndarray | None:
        turb = next((e for e in self.effects if e.patch.get("gusts")), None)
        if turb is None:
            return None
        w20 = turb.params["w20_ms"]
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
        series = _core.turbulence_series(w20, self.altitude(trim), trim.airspeed, dt, float(t[-1] - t[0]) + dt,
                                         int(seed))
        return series[: len(t)]

    def altitude(self, trim: TrimState) -> float:
        """Height above ground [m] at a trim state (what the Dryden scales are taken at)."""
        return self.parameters["h0_agl"] - float(trim.q[2])

    # Trim ---------------------------------------------------------------
    def trim(self, delta_l: float = 0.0, delta_r: float = 0.0, heading: float = 0.0,
             position=(0.0, 0.0, 150.0), params: dict | None = None) -> TrimState:
        """Steady glide for constant strokes: v' = 0 with the capsule's linear
        velocity, attitude and the internal geometry free; position held."""
        m = self.system.model
        p = self.parameter_vector(params)
        inputs = self.input_table([0.0, 1.0], [delta_l] * 2, [delta_r] * 2)
        q0 = _core.neutral(m)
        q0[:3] = position
        v0 = np.zeros(m.nv)
        v0[:3] = [9.6, 0.0, 4.8]
        st = _core.glide_trim(self.system, p, inputs, q0, v0)
        q = rotate_heading(st.q, heading - heading_of(st.q))
        return self._trim_report(q, st.v, p, inputs, delta_l, delta_r)

    def _trim_report(self, q, v, p, inputs, delta_l, delta_r) -> TrimState:
        m = self.system.model
        d = m.create_data()
        _core.forward_kinematics(m, d, q, v)
        R0, p0 = d.oMi[0]
        v_world = R0 @ v[:3]
        can = m.body_index("canopy")
        cg = self.description.tree.site("canopy_cg").p
        air = _core.air_data(self.system, p, inputs, 0.0, q, v)
        hs = float(np.hypot(*v_world[:2]))
        rel = R0.T @ (_core.point_position(d, can, cg) - p0)
        return TrimState(q=q, v=v, airspeed=float(air["V"]), horizontal_speed=hs, sink_rate=float(v_world[2]),
                         glide_ratio=hs / float(v_world[2]), alpha=float(air["alpha"]),
                         relative_position=rel, delta_l=delta_l, delta_r=delta_r)

    # Simulation ---------------------------------------------------------
    def simulate(self, t, delta_l, delta_r, x0: TrimState | None = None, seed: int = 0, params: dict | None = None,
                 **options) -> _core.Trajectory:
        """Fly the commanded strokes from a trim (default: trim at the first strokes)."""
        t = np.asarray(t, float)
        delta_l = np.broadcast_to(np.asarray(delta_l, float), t.shape)
        delta_r = np.broadcast_to(np.asarray(delta_r, float), t.shape)
        if x0 is None:
            x0 = self.trim(float(delta_l[0]), float(delta_r[0]), params=params)
        p = self.parameter_vector(params)
        inputs = self.input_table(t, delta_l, delta_r, self.gusts(t, x0, seed))
        q0 = x0.q if not self.is_rigid else _core.locked_configuration(self.description.system, self.system, x0.q)
        v0 = x0.v if not self.is_rigid else np.concatenate([x0.v[:6]])
        return self.description.simulate(t, inputs, q0, v0, params=p, system=self.system, **options)


def heading_of(q):
    """The root body's (the capsule's free joint: position, then quaternion x, y, z, w) heading [rad]
    in a configuration, or per row of a trajectory's q."""
    x, y, z, w = np.moveaxis(np.asarray(q, float)[..., 3:7], -1, 0)
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def rotate_heading(q, dpsi: float) -> np.ndarray:
    """The whole system turned about the world vertical through the capsule CG."""
    q = np.array(q, float)
    c, s = math.cos(dpsi / 2), math.sin(dpsi / 2)
    x, y, z, w = q[3:7]
    # (0, 0, s, c) * (x, y, z, w): rotation about world z applied first in the world frame.
    q[3:7] = [c * x - s * y, c * y + s * x, c * z + s * w, c * w - s * z]
    return q
