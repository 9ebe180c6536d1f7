"""The multibody functions of the C++ core (rnea, crba, aba, ...) as the package exports them.

nanobind refuses an argument it cannot convert (a matrix where a vector is wanted, text, a
wrong-sized point) with a generic TypeError listing the signature, and a malformed ``fext`` with
``std::bad_cast``. Each function here (and ModelBuilder's methods) calls the core directly and only on such a failure looks at
its arguments, to raise ModelError naming the argument and the shape it needs; a good call costs
one Python call more (docs/multibody.md)."""
from __future__ import annotations

import functools
import numbers

import numpy as np

from .. import _core

# Each function's arguments in order (bindings/multibody.cpp).
SIGNATURES = {
    "neutral": ("model",),
    "integrate": ("model", "q", "v"),
    "difference": ("model", "q0", "q1"),
    "normalize": ("model", "q"),
    "tangent_map": ("model", "q"),
    "forward_kinematics": ("model", "data", "q", "v", "a"),
    "point_position": ("data", "body", "point"),
    "point_velocity": ("data", "body", "point"),
    "point_acceleration": ("data", "body", "point"),
    "body_jacobian": ("model", "data", "body", "frame"),
    "point_jacobian": ("model", "data", "body", "point"),
    "rnea": ("model", "data", "q", "v", "a", "fext"),
    "nonlinear_effects": ("model", "data", "q", "v"),
    "crba": ("model", "data", "q"),
    "aba": ("model", "data", "q", "v", "tau", "fext"),
    "rnea_derivatives": ("model", "data", "q", "v", "a", "fext"),
    "aba_derivatives": ("model", "data", "q", "v", "tau", "fext"),
    "kinetic_energy": ("model", "data", "q", "v"),
    "potential_energy": ("model", "data", "q"),
    "momentum": ("model", "data", "q", "v"),
}
# ModelBuilder's methods, checked the same way (after self).
METHODS = {
    "add_body": ("name", "parent", "joint", "placement_R", "placement_t", "mass", "com", "inertia", "axis", "axis2"),
    "set_gravity": ("gravity",),
}
SIZES = {"q": "nq", "q0": "nq", "q1": "nq", "v": "nv", "a": "nv", "tau": "nv"}
SHAPES = {"point": ((3,), "3 numbers (a point in the body frame)"), "placement_t": ((3,), "3 numbers (the joint's position in the parent frame)"),
          "com": ((3,), "3 numbers (the centre of mass in the body frame)"),
          "axis": ((3,), "3 numbers (a direction)"), "axis2": ((3,), "3 numbers (a direction)"),
          "gravity": ((3,), "3 numbers [m/s^2]"), "placement_R": ((3, 3), "a 3 x 3 rotation matrix"),
          "inertia": ((3, 3), "a 3 x 3 inertia matrix about the centre of mass"), "mass": ((), "a number [kg]")}
NAMES = ("frame", "name", "parent", "joint")


def _shape(value, name: str, shape: tuple, what: str) -> None:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _core.ModelError(f"{name} must be {what}, got {value!r:.80}") from None
    if a.shape != shape:
        raise _core.ModelError(f"{name} must be {what}, got an array of shape {a.shape}")


def _explain(params: tuple, args: tuple, kwargs: dict) -> None:
    """Raise ModelError for the first argument the core cannot take; return if none is found."""
    given = {**dict(zip(params, args)), **kwargs}
    if len(args) > len(params) or set(kwargs) - set(params):
        return
    model = given.get("model")
    for name, kind in (("model", _core.Model), ("data", _core.Data)):
        if name in params and not isinstance(given.get(name), kind):
            raise _core.ModelError(f"{name} must be an alexcore.{kind.__name__}, got {given.get(name)!r:.80}")
    if "body" in given and (isinstance(given["body"], bool) or not isinstance(given["body"], numbers.Integral)):
        raise _core.ModelError(f"body must be an integer body index, got {given['body']!r:.80}")
    for name in NAMES:
        if name in given and not isinstance(given[name], str):
            what = " (local, world, local_world_aligned)" if name == "frame" else ""
            raise _core.ModelError(f"{name} must be a name{what}, got {given[name]!r:.80}")
    for name, size in SIZES.items():
        if given.get(name) is not None and name in params:
            n = getattr(model, size)
            _shape(given[name], name, (n,), f"a vector of {size} = {n} numbers")
    for name, (shape, what) in SHAPES.items():
        if name in given:
            _shape(given[name], name, shape, what)
    if given.get("fext") is not None:
        _shape(given["fext"], "fext", (model.nbodies, 6),
               f"an (nbodies = {model.nbodies}) x 6 array of [force, torque] rows")


def _checked(fn, params: tuple, method: bool = False):
    @functools.wraps(fn)
    def call(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except (TypeError, RuntimeError) as e:
            if isinstance(e, _core.SimulationError):
                raise
            _explain(params, args[1:] if method else args, kwargs)
            raise

    return call


globals().update({name: _checked(getattr(_core, name), params) for name, params in SIGNATURES.items()})
for _name, _params in METHODS.items():   # once per process: the core's own method is wrapped
    if not hasattr(getattr(_core.ModelBuilder, _name), "__wrapped__"):
        setattr(_core.ModelBuilder, _name, _checked(getattr(_core.ModelBuilder, _name), _params, method=True))
__all__ = list(SIGNATURES)
