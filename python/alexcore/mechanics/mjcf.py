"""MJCF export of a constrained system, so MuJoCo runs exactly our model:
joint spring-dampers as joint attributes, coincident points as `connect`
equalities, a hinge loop closure as two `connect`s along its axis, constant
distances as fixed-length tendons, welds as `weld` equalities, control lines
as tendons pulled by constant-force actuators."""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .model import _fmt, to_mjcf
from .system import SystemDescription


def system_to_mjcf(desc: SystemDescription, path=None, params: dict | None = None, inputs: dict | None = None,
                   timestep: float = 0.0005, solref: str = "0.002 1") -> tuple[str, dict]:
    """Returns (xml, ctrl): ctrl maps actuator index to its constant control
    (minus the control-line tension at the given inputs)."""
    p = desc.parameters | (params or {})
    value = lambda x: p[x] if isinstance(x, str) else float(x)
    names = desc.model.body_names
    body = lambda i: "world" if i < 0 else names[i]
    joint_attrs: dict = {}
    sites: dict = {}
    tendons, equalities, actuators, ctrl = [], [], [], {}

    def add_site(b, point, tag):
        name = f"s{sum(len(v) for v in sites.values())}_{tag}"
        sites.setdefault(body(b), []).append((name, np.asarray(point, float)))
        return name

    for e in desc.elements:
        kind, n = e["type"], e["name"]
        if kind == "joint_spring_damper":
            k, c, qr = value(e["stiffness"]), value(e["damping"]), value(e["q_ref"])
            attr = joint_attrs.get((names[e["body"]], e["dof"]), "")
            joint_attrs[(names[e["body"]], e["dof"])] = (attr + f' damping="{c:.17g}"' * int(c != 0)
                                                          + f' stiffness="{k:.17g}" springref="{qr:.17g}"' * int(k != 0))
        elif kind == "coincident":
            equalities.append(f'<connect name={quoteattr(n)} site1="{add_site(e["body_a"], e["point_a"], n)}" '
                              f'site2="{add_site(e["body_b"], e["point_b"], n)}" solref="{solref}"/>')
        elif kind == "hinge":
            for s, off in (("0", 0.0), ("1", 0.5)):
                a = np.asarray(e["point_a"]) + off * np.asarray(e["axis_a"]) / np.linalg.norm(e["axis_a"])
                b = np.asarray(e["point_b"]) + off * np.asarray(e["axis_b"]) / np.linalg.norm(e["axis_b"])
                equalities.append(f'<connect name={quoteattr(n + s)} site1="{add_site(e["body_a"], a, n)}" '
                                  f'site2="{add_site(e["body_b"], b, n)}" solref="{solref}"/>')
        elif kind in ("distance", "control_line", "point_spring_damper"):
            sa, sb = add_site(e["body_a"], e["point_a"], n), add_site(e["body_b"], e["point_b"], n)
            attrs = ""
            if kind == "point_spring_damper":
                if e["tension_only"] or len(e["curve_x"]):
                    raise ValueError(f"{n}: MuJoCo tendons cannot express tension-only or curved springs")
                attrs = (f' stiffness="{value(e["stiffness"]):.17g}" damping="{value(e["damping"]):.17g}"'
                         f' springlength="{value(e["rest_length"]):.17g}"')
            tendons.append(f'<spatial name={quoteattr(n)}{attrs}><site site="{sa}"/><site site="{sb}"/></spatial>')
            if kind == "distance":  # MuJoCo keeps (length - length at qpos0) = polycoef[0]
                equalities.append(f'<tendon name={quoteattr(n)} tendon1={quoteattr(n)} '
                                  f'polycoef="{e["length"] - e["design_length"]:.17g} 0 0 0 0" solref="{solref}"/>')
            elif kind == "control_line":
                delta = (inputs or {}).get(e["input"], 0.0)
                ctrl[len(actuators)] = -max(0.0, value(e["F0"]) + value(e["k"]) * delta)
                actuators.append(f'<general name={quoteattr(n)} tendon={quoteattr(n)} gainprm="1" '
                                 f'ctrllimited="false"/>')
        elif kind in ("parafoil_aero", "apparent_mass"):
            continue   # aerodynamics has no MJCF form: MuJoCo runs the mechanism
        elif kind == "weld":
            target = "" if e["body_b"] < 0 else f' body2={quoteattr(body(e["body_b"]))}'
            equalities.append(f'<weld name={quoteattr(n)} body1={quoteattr(body(e["body_a"]))}{target} solref="{solref}"/>')
        else:
            raise ValueError(f"{n}: no MJCF form for element type {kind!r}")
    section = lambda tag, items: f"  <{tag}>\n" + "".join(f"    {i}\n" for i in items) + f"  </{tag}>" if items else ""
    extra = "\n".join(s for s in (section("tendon", tendons), section("equality", equalities),
                                  section("actuator", actuators)) if s)
    xml = to_mjcf(desc.model, None, name=desc.tree.name, extra=extra, joint_attrs=joint_attrs, sites=sites,
                  timestep=timestep)
    if path is not None:
        Path(path).write_text(xml)
    return xml, ctrl


def _roll_quaternions(model, x, shift: int) -> np.ndarray:
    out = np.array(x, float)
    for i in range(model.nbodies):
        b = model.body(i)
        k = {"free": b["idx_q"] + 3, "spherical": b["idx_q"]}.get(b["joint"])
        if k is not None:
            out[k:k + 4] = np.roll(out[k:k + 4], shift)
    return out


def qpos_from_q(model, q) -> np.ndarray:
    """alexcore q (quaternions x y z w) to MuJoCo qpos (w x y z)."""
    return _roll_quaternions(model, q, 1)


def q_from_qpos(model, qpos) -> np.ndarray:
    """MuJoCo qpos (quaternions w x y z) to alexcore q (x y z w)."""
    return _roll_quaternions(model, qpos, -1)
