"""Natural modes about a steady state: frequency, damping and a readable
label per mode, from the C++ linearisation (reduced coordinates on the
constraint manifold, Ridders' extrapolated differences)."""
from __future__ import annotations

import numpy as np

from .. import _core
from .system import SystemDescription, load_system

# Below this |eigenvalue| [rad/s] a mode is rigid-body motion or an ignorable coordinate.
RIGID_BODY_EIG = 1e-4


def relative_motion_measures(desc: SystemDescription, q) -> np.ndarray:
    """[x_rel, y_rel, z_rel, roll_rel, pitch_rel, yaw_rel, capsule roll, capsule pitch] of the
    canopy CG relative to the capsule (capsule axes; Euler 3-2-1 of R_cap^T R_canopy)."""
    m = desc.model
    d = m.create_data()
    _core.forward_kinematics(m, d, q)
    cap, can = m.body_index("capsule"), m.body_index("canopy")
    site = desc.tree.site("canopy_cg")
    (R0, p0), (Rc, _) = d.oMi[cap], d.oMi[can]
    p = R0.T @ (_core.point_position(d, can, site.p) - p0)
    Rr = R0.T @ Rc
    euler = lambda R: (np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0]))
    rr, pr, yr = euler(Rr)
    rc, pc, _ = euler(R0)
    return np.array([*p, rr, pr, yr, rc, pc])


def _label(shape: np.ndarray, lines_length: float) -> str:
    """The dominant relative-motion channel of a mode shape (normalised to a
    unit largest joint motion). "pendulum" when the capsule's attitude change
    explains less than half of it (the system swings rather than the capsule
    moving relative to the canopy); "rigging (local)" when the relative pose
    hardly moves."""
    x, y, _, _, _, yaw, roll, pitch = np.abs(shape)
    if max(x, y, yaw) < 0.1:
        return "rigging (local)"
    if yaw >= max(x, y):
        return "relative yaw (twist)"
    if y >= x:
        return "lateral" if y > 0.5 * lines_length * roll else "pendulum roll"
    return "longitudinal" if x > 0.5 * lines_length * pitch else "pendulum pitch"


def modes(desc: SystemDescription, q, v=None, params=None, inputs=None, t: float = 0.0, system=None) -> list[dict]:
    """Modes of the linearised dynamics about (q, v), lowest frequency first."""
    system = system or desc.system
    m = system.model
    v = np.zeros(m.nv) if v is None else np.asarray(v, float)
    p = params if isinstance(params, np.ndarray) else desc.parameter_vector(params)
    if inputs is None:
        inputs = _core.InputTable(list(system.input_names), np.array([0.0, 1.0]), np.zeros((2, len(system.input_names))))
    lin = _core.linearize(system, p, inputs, t, q, v)
    A, N = lin["A"], lin["N"]
    nd = N.shape[1]
    eigval, eigvec = np.linalg.eig(A)
    # Output Jacobian of the relative-motion measures w.r.t. the tangent of q (kinematics only).
    h = 1e-6
    J = np.column_stack([(relative_motion_measures(desc, _core.integrate(m, q, h * e))
                          - relative_motion_measures(desc, _core.integrate(m, q, -h * e))) / (2 * h)
                         for e in np.eye(m.nv)])
    lines_length = abs(desc.tree.design_frames["canopy"][1][2])
    out = []
    for lam, vec in zip(eigval, eigvec.T):
        if lam.imag < -1e-9 or abs(lam) < RIGID_BODY_EIG:
            continue  # one of each conjugate pair; rigid-body motion
        dq = N @ vec[:nd]
        dq = dq / (np.max(np.abs(dq)) or 1.0)
        shape = J @ dq
        label = _label(shape, lines_length)
        out.append(dict(freq_hz=float(abs(lam.imag) / (2 * np.pi)), damping=float(-lam.real / abs(lam)),
                        eigenvalue=[float(lam.real), float(lam.imag)],
                        label=label if abs(lam.imag) > 1e-9 else f"aperiodic ({label})",
                        shape={k: float(abs(s)) for k, s in zip(
                            ["x_rel_m", "y_rel_m", "z_rel_m", "roll_rel_rad", "pitch_rel_rad", "yaw_rel_rad",
                             "capsule_roll_rad", "capsule_pitch_rad"], shape)}))
    out.sort(key=lambda d: (d["freq_hz"], -d["damping"]))
    return out


def suspended_equilibrium(desc: SystemDescription, params=None):
    """The mechanism hanging at rest under gravity from a canopy held at its
    design pose (the paper's geometric modes, without aerodynamics)."""
    held = desc
    if "hold" not in desc.system.constraint_names:
        held = load_system(dict(desc.tree.raw), desc.tree.source)
        held.hold("canopy")
    p = held.parameter_vector(params)
    inputs = _core.InputTable(list(held.system.input_names), np.array([0.0, 1.0]),
                              np.zeros((2, len(held.system.input_names))))
    st = _core.solve_steady_state(held.system, p, inputs, _core.neutral(held.model), np.zeros(held.model.nv), tol=1e-9)
    return held, st


def trim_modes(flight, delta_l: float = 0.0, delta_r: float = 0.0) -> list[dict]:
    """Modes of the flying system about its glide trim (aerodynamics included)."""
    trim = flight.trim(delta_l, delta_r)
    return modes(flight.description, trim.q, trim.v, params=flight.parameter_vector(),
                 inputs=flight.input_table([0.0, 1.0], [delta_l] * 2, [delta_r] * 2), system=flight.system)
