"""Model files (TOML) and the MJCF export.

A model file describes the tree in its *design configuration*: every body's
frame origin, every point, as coordinates in the rig frame (the root body's
frame at q = neutral), or in a named design frame with ``{frame = "canopy",
p = [x, y, z]}``. The loader turns them into joint placements relative to the
parent body and inertias in body frames, so the file reads like the reference
sheet. See ``data/alex.toml`` and docs/model-format.md.
"""
from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _core
from ..config import DATA_DIR, settings
from ..keys import check_keys, check_table, read_toml



class ModelFileError(ValueError):
    """A model file that cannot be read; the message names the file and the entry."""


def _real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


_SEQUENCE = (list, tuple, np.ndarray)   # TOML gives lists; dicts made in Python may hold arrays


def keys(table, known, where: str) -> dict:
    """The table, after checking it is one and holds only known keys (ModelFileError naming where)."""
    check_keys(check_table(table, where, ModelFileError), known, where, ModelFileError)
    return table


def tables(value, where: str) -> list:
    """An array of tables ([[body]], [[force]], ...), checked to be one."""
    if not (isinstance(value, _SEQUENCE) and all(isinstance(v, dict) for v in value)):
        raise ModelFileError(f"{where}: must be an array of tables ([[...]]), got {value!r}")
    return value


def number(value, where: str) -> float:
    """A finite number of a model file (not a bool, not a string); ModelFileError naming where."""
    if not _real(value):
        raise ModelFileError(f"{where}: must be a finite number, got {value!r}")
    return float(value)


def text(value, where: str) -> str:
    if not isinstance(value, str):
        raise ModelFileError(f"{where}: must be a string, got {value!r}")
    return value


def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@dataclass
class Site:
    """A named point fixed to a body, in that body's frame."""
    name: str
    body: str
    p: np.ndarray


@dataclass
class ModelDescription:
    """What a model file says, resolved to body frames; ``model`` is the C++ tree."""
    name: str
    model: _core.Model
    sites: dict[str, Site]
    design_frames: dict[str, tuple[np.ndarray, np.ndarray]]   # body -> (R, origin) in the rig frame
    q_design: np.ndarray
    raw: dict = field(repr=False, default_factory=dict)
    source: str = "<memory>"

    def site(self, name: str) -> Site:
        try:
            return self.sites[name]
        except KeyError:
            raise ModelFileError(f"{self.source}: no site named '{name}' (have: {', '.join(self.sites)})") from None


class _Resolver:
    """Turns point specs of a model file into rig-frame coordinates."""

    def __init__(self, frames: dict, source: str):
        self.source = source
        self.frames = {"rig": (np.eye(3), np.zeros(3))}
        for name, spec in check_table(frames, f"{source}: [frames]", ModelFileError).items():
            spec = keys(spec, settings("model_keys")["frame"], f"{source}: frames.{name}")
            R = rpy_matrix(np.radians(self._vec(spec.get("rpy_deg", [0, 0, 0]), f"frames.{name}.rpy_deg")))
            self.frames[name] = (R, self.point(spec.get("origin", [0, 0, 0]), f"frames.{name}.origin"))

    def _vec(self, value, where) -> np.ndarray:
        if not (isinstance(value, _SEQUENCE) and len(value) == 3 and all(map(_real, value))):
            raise ModelFileError(f"{self.source}: {where} must be three finite numbers, got {value!r}")
        return np.array(value, dtype=float)

    def _frame(self, spec: dict, where) -> tuple[np.ndarray, np.ndarray]:
        frame = spec.get("frame", "rig")
        if not isinstance(frame, str) or frame not in self.frames:
            raise ModelFileError(f"{self.source}: {where} names unknown frame {frame!r} (have: {', '.join(self.frames)})")
        return self.frames[frame]

    def point(self, spec, where) -> np.ndarray:
        if isinstance(spec, dict) and "lerp" in spec:   # P0 + s (P1 - P0)
            keys(spec, settings("model_keys")["lerp"], f"{self.source}: {where}")
            ends = spec["lerp"]
            if not (isinstance(ends, _SEQUENCE) and len(ends) == 2):
                raise ModelFileError(f"{self.source}: {where}.lerp must be two points, got {ends!r}")
            p0, p1 = (self.point(x, f"{where}.lerp") for x in ends)
            return p0 + number(spec.get("s", 0.5), f"{self.source}: {where}.s") * (p1 - p0)
        if isinstance(spec, dict):
            keys(spec, settings("model_keys")["point"], f"{self.source}: {where}")
            R, o = self._frame(spec, where)
            return o + R @ self._vec(spec.get("p"), f"{where}.p")
        return self._vec(spec, where)

    def direction(self, spec, where) -> np.ndarray:
        if isinstance(spec, dict):
            keys(spec, settings("model_keys")["direction"], f"{self.source}: {where}")
            return self._frame(spec, where)[0] @ self._vec(spec.get("d"), f"{where}.d")
        return self._vec(spec, where)


def _matrix(value, where: str) -> np.ndarray:
    """3 numbers (a diagonal) or a 3x3 matrix."""
    rows = value if len(value) == 3 and all(isinstance(r, _SEQUENCE) for r in value) else [value]
    if not all(len(r) == 3 and all(map(_real, r)) for r in rows):
        raise ModelFileError(f"{where} must be 3 finite numbers or a 3x3 matrix, got {value!r}")
    a = np.array(value, dtype=float)
    return np.diag(a) if a.ndim == 1 else a


def _points(value, count: int | None, where: str) -> list:
    if not (isinstance(value, _SEQUENCE) and len(value) and (count is None or len(value) == count)):
        raise ModelFileError(f"{where} must be a list of {count or 'one or more'} points, got {value!r}")
    return value


def _inertia(spec, mass, R_body, o_body, res: _Resolver, where):
    """(com, I_com) in the body frame from an inertia spec of the model file."""
    if isinstance(spec, _SEQUENCE):
        return None, _matrix(spec, f"{res.source}: {where}.inertia")
    if not isinstance(spec, dict) or len(spec) != 1:
        raise ModelFileError(f"{res.source}: {where}.inertia must be a list or one of cuboid/rod/point_masses/triangle")
    (kind, value), = spec.items()
    to_body = lambda p: R_body.T @ (p - o_body)
    if kind == "cuboid":
        lx, ly, lz = res._vec(value, f"{where}.inertia.cuboid")
        return None, mass / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])
    if kind == "rod":
        a, b = (to_body(res.point(p, f"{where}.inertia.rod"))
                for p in _points(value, 2, f"{res.source}: {where}.inertia.rod"))
        L = np.linalg.norm(b - a)
        if L <= 0:
            raise ModelFileError(f"{res.source}: {where}: rod of zero length")
        u = (b - a) / L
        # A thin rod has no inertia about its axis; keep a small one so the
        # inertia stays positive definite (the rods never spin about it).
        Iperp = mass * L**2 / 12.0
        I = Iperp * (np.eye(3) - np.outer(u, u)) + 1e-4 * Iperp * np.outer(u, u)
        return 0.5 * (a + b), I
    if kind in ("point_masses", "triangle"):
        # a triangle is a plate of thickness 0: m/3 at each edge midpoint
        value = _points(value, 3 if kind == "triangle" else None, f"{res.source}: {where}.inertia.{kind}")
        pts = np.array([to_body(res.point(p, f"{where}.inertia.{kind}")) for p in value])
        if kind == "triangle":
            pts = 0.5 * (pts + np.roll(pts, -1, axis=0))
        c = pts.mean(axis=0)
        m = mass / len(pts)
        I = sum(m * (np.dot(r, r) * np.eye(3) - np.outer(r, r)) for r in pts - c)
        return c, I
    raise ModelFileError(f"{res.source}: {where}.inertia: unknown kind '{kind}' (cuboid, rod, point_masses, triangle)")


def load_model(path_or_dict, source: str | None = None) -> ModelDescription:
    """Read a model file (TOML path, or an already parsed dict). Unknown tables and keys are
    errors naming the file, table and key (data/model_keys.toml lists the known ones)."""
    if isinstance(path_or_dict, dict):
        raw, source = path_or_dict, source or "<dict>"
    else:
        source = str(path_or_dict)
        raw = read_toml(path_or_dict, ModelFileError, "model file")
    keys(raw, settings("model_keys")["top"], f"{source}: top level")
    res = _Resolver(raw.get("frames", {}), source)
    bodies = tables(raw.get("body", []), f"{source}: [[body]]")
    if not bodies:
        raise ModelFileError(f"{source}: no [[body]] entries")
    builder = _core.ModelBuilder()
    meta = keys(raw.get("model", {}), settings("model_keys")["model"], f"{source}: [model]")
    if "gravity" in meta:
        builder.set_gravity(res._vec(meta["gravity"], "model.gravity"))
    design: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for k, b in enumerate(bodies):
        where = f"body[{k}]" + (f" '{b['name']}'" if isinstance(b.get("name"), str) else "")
        keys(b, settings("model_keys")["body"], f"{source}: {where}")
        for key in ("name", "joint", "mass", "inertia"):
            if key not in b:
                raise ModelFileError(f"{source}: {where} has no '{key}'")
        name, joint = text(b["name"], f"{source}: {where}.name"), text(b["joint"], f"{source}: {where}.joint")
        parent = text(b.get("parent", "world"), f"{source}: {where}.parent")
        mass = number(b["mass"], f"{source}: {where}.mass")
        R = rpy_matrix(np.radians(res._vec(b.get("rpy_deg", [0, 0, 0]), f"{where}.rpy_deg")))
        if "frame" in b:  # body axes = a named design frame's axes
            R = res._frame(b, where)[0]
        o = res.point(b.get("origin", [0, 0, 0]), f"{where}.origin")
        if parent == "world":
            Rp, op = np.eye(3), np.zeros(3)
        elif parent in design:
            Rp, op = design[parent]
        else:
            raise ModelFileError(f"{source}: {where}: unknown parent '{parent}' (parents come first; no cycles)")
        com, I = _inertia(b["inertia"], mass, R, o, res, where)
        if "com" in b:
            com = R.T @ (res.point(b["com"], f"{where}.com") - o)
        if com is None:
            com = np.zeros(3)
        axis = R.T @ res.direction(b.get("axis", [1, 0, 0]), f"{where}.axis")
        # A universal joint's second axis turns with the first rotation; at the
        # design configuration that frame is the body frame.
        axis2 = R.T @ res.direction(b.get("axis2", [0, 1, 0]), f"{where}.axis2")
        try:
            builder.add_body(name, parent, joint, Rp.T @ R, Rp.T @ (o - op), mass, com, I, axis, axis2)
        except ValueError as e:
            raise ModelFileError(f"{source}: {where}: {e}") from None
        design[name] = (R, o)
    model = builder.build()
    sites = {}
    for name, s in check_table(raw.get("sites", {}), f"{source}: [sites]", ModelFileError).items():
        s = keys(s, settings("model_keys")["site"], f"{source}: sites.{name}")
        if s.get("body") == "world":
            sites[name] = Site(name, "world", res.point(s.get("p"), f"sites.{name}.p"))
            continue
        if not isinstance(s.get("body"), str) or s["body"] not in design:
            raise ModelFileError(f"{source}: site '{name}' names unknown body {s.get('body')!r}")
        R, o = design[s["body"]]
        sites[name] = Site(name, s["body"], R.T @ (res.point(s.get("p"), f"sites.{name}.p") - o))
    return ModelDescription(text(meta.get("name", Path(source).stem), f"{source}: model.name"), model, sites,
                            design, _core.neutral(model), raw, source)


def alex_model_description() -> ModelDescription:
    """The built-in ALEX model (data/alex.toml)."""
    return load_model(DATA_DIR / "alex.toml")


def alex_model() -> _core.Model:
    """The built-in ALEX tree as a Model."""
    return alex_model_description().model


def _fmt(a) -> str:
    return " ".join(f"{x:.17g}" for x in np.ravel(a))


def to_mjcf(model: _core.Model, path=None, name: str = "alexcore", extra: str = "",
            joint_attrs: dict | None = None, sites: dict | None = None, timestep: float = 0.001) -> str:
    """Export the tree as MuJoCo MJCF, loadable by MuJoCo and by Pinocchio.

    Joints are written in alexcore's q/v order (a universal joint as two
    hinges in one body), so q and v pass between the libraries unchanged but
    for quaternion order (MuJoCo: w first). The constrained export
    (alexcore.mechanics.mjcf) adds ``extra`` MJCF sections (tendons, equalities,
    actuators), per-joint attributes ``joint_attrs[(body, dof)]`` (e.g.
    damping) and ``sites[body] = [(name, point), ...]``.
    """
    from xml.sax.saxutils import quoteattr   # here: it imports urllib.request, which costs ~0.05 s
    joint_attrs = joint_attrs or {}
    sites = sites or {}
    children: dict[int, list[int]] = {}
    for i in range(model.nbodies):
        children.setdefault(model.body(i)["parent"], []).append(i)

    def quat_wxyz(R):
        w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
        if w > 1e-6:
            return [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)]
        # 180-degree rotation: take the axis from the largest diagonal term.
        k = int(np.argmax(np.diag(R)))
        i, j = (k + 1) % 3, (k + 2) % 3
        s = math.sqrt(max(0.0, 1 + R[k, k] - R[i, i] - R[j, j])) * 2
        q = [0.0, 0.0, 0.0, 0.0]
        q[1 + k] = s / 4
        q[1 + i] = (R[i, k] + R[k, i]) / s
        q[1 + j] = (R[j, k] + R[k, j]) / s
        q[0] = (R[j, i] - R[i, j]) / s
        return q

    lines = []

    def emit(i, depth):
        b = model.body(i)
        pad = "  " * depth
        lines.append(f'{pad}<body name={quoteattr(b["name"])} pos="{_fmt(b["placement_t"])}" '
                     f'quat="{_fmt(quat_wxyz(b["placement_R"]))}">')
        I = b["inertia"]
        lines.append(f'{pad}  <inertial pos="{_fmt(b["com"])}" mass="{b["mass"]:.17g}" '
                     f'fullinertia="{_fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>')
        jn = b["name"]
        kind = b["joint"]
        attr = lambda dof: joint_attrs.get((jn, dof), "")
        if kind == "free":
            lines.append(f'{pad}  <freejoint name={quoteattr(jn)}/>')
        elif kind in ("revolute", "prismatic"):
            mj = "hinge" if kind == "revolute" else "slide"
            lines.append(f'{pad}  <joint name={quoteattr(jn)} type="{mj}" axis="{_fmt(b["axis"])}" {attr(0)}/>')
        elif kind == "spherical":
            lines.append(f'{pad}  <joint name={quoteattr(jn)} type="ball" {attr(0)}/>')
        elif kind == "universal":
            lines.append(f'{pad}  <joint name={quoteattr(jn + "_1")} type="hinge" axis="{_fmt(b["axis"])}" {attr(0)}/>')
            lines.append(f'{pad}  <joint name={quoteattr(jn + "_2")} type="hinge" axis="{_fmt(b["axis2"])}" {attr(1)}/>')
        for site_name, p in sites.get(jn, []):
            lines.append(f'{pad}  <site name={quoteattr(site_name)} pos="{_fmt(p)}"/>')
        for c in children.get(i, []):
            emit(c, depth + 1)
        lines.append(f"{pad}</body>")

    for root in children.get(-1, []):
        emit(root, 2)
    g = model.gravity
    xml = "\n".join([
        f'<mujoco model={quoteattr(name)}>',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option gravity="{_fmt(g)}" integrator="RK4" timestep="{timestep}"/>',
        '  <worldbody>', *[f'    <site name={quoteattr(n)} pos="{_fmt(p)}"/>' for n, p in sites.get("world", [])],
        *lines, '  </worldbody>',
        extra,
        '</mujoco>', ""])
    if path is not None:
        Path(path).write_text(xml)
    return xml


def save_model_text(model: _core.Model, path) -> None:
    """Write the model in the C++ text format (serialize_model), whole or not at all."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(_core.serialize_model(model))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def load_model_text(path) -> _core.Model:
    """Read a model written by save_model_text (Model.save); ModelError names the file and line."""
    return _core.read_model_file(str(path))
