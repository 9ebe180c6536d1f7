"""Constrained systems from model files: loop closures, force elements,
parameters and inputs on top of the tree (see docs/model-format.md), and the
DAE simulation of them (C++: SUNDIALS IDAS, GGL index-2 form)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..keys import check_table
from ..config import DATA_DIR, settings
from .model import ModelDescription, ModelFileError, _Resolver, keys, load_model, number, tables, text

# The constraint and force element kinds with their fields (C++ system_builder.hpp): the one table.
_KINDS = {kind.name: kind for kind in _core.element_kinds()}


@dataclass
class SystemDescription:
    """A model file resolved: the tree, the C++ System and its defaults."""
    tree: ModelDescription
    system: _core.System
    elements: list[dict] = field(default_factory=list)   # resolved constraints and forces, in order
    groups: dict[str, list[str]] = field(default_factory=dict)  # named parameter groups (e.g. the lateral 13)
    parameter_sets: dict[str, dict] = field(default_factory=dict)  # named overrides (e.g. "mechanism")

    def add(self, element: dict, where: str = "") -> None:
        """Adds a resolved constraint or force element (dict as load_system makes them: its type, its name
        and the fields of its kind)."""
        kind = _KINDS.get(element["type"])
        fields = {f.name: element[f.name] for f in kind.fields if f.name in element} if kind else {}
        try:
            self.system.add_element(element["type"], element["name"], fields)
        except ValueError as e:
            raise ModelFileError(f"{self.tree.source}: {where or element.get('name')}: {e}") from None
        self.elements.append(element)

    def hold(self, body: str, name: str = "hold") -> None:
        """Welds a body to the world at its design pose (the suspended configuration)."""
        R, o = self.tree.design_frames[body]
        self.add(dict(type="weld", name=name, body_a=self.body(body), body_b=-1, R_ba=R, t_ba=o))

    @property
    def model(self) -> _core.Model:
        return self.system.model

    @property
    def parameters(self) -> dict[str, float]:
        return dict(zip(self.system.parameter_names, self.system.parameter_values))

    def parameter_vector(self, overrides: dict | None = None) -> np.ndarray:
        p = np.array(self.system.parameter_values, dtype=float)
        for name, value in (overrides or {}).items():
            p[self.system.parameter_index(name)] = value
        return p

    def body(self, name: str) -> int:
        return -1 if name == "world" else self.model.body_index(name)

    def simulate(self, t_out, inputs: _core.InputTable | None = None, q0=None, v0=None,
                 params: dict | np.ndarray | None = None, system=None, **options) -> _core.Trajectory:
        """Integrate from (q0, v0) (default: design configuration at rest) and
        sample at t_out. options: rtol, atol_q, atol_v, max_step, max_steps, max_wall_s, newton_coefficient,
        iteration_matrix ('analytic' or 'differences')."""
        system = system or self.system
        model = system.model
        t_out = np.asarray(t_out, dtype=float)
        if inputs is None:
            names = list(system.input_names)
            inputs = _core.InputTable(names, np.array([t_out[0], t_out[-1] + 1.0]), np.zeros((2, len(names))))
        p = params if isinstance(params, np.ndarray) else self.parameter_vector(params)
        q0 = _core.neutral(model) if q0 is None else np.asarray(q0, float)
        v0 = np.zeros(model.nv) if v0 is None else np.asarray(v0, float)
        opt = _core.SimulationOptions()
        for k, val in options.items():
            if not hasattr(opt, k):
                raise ValueError(f"unknown simulation option '{k}'")
            setattr(opt, k, val)
        return _core.simulate_dae(system, p, inputs, q0, v0, t_out, opt)

    def rigid(self, q_ref=None) -> _core.System:
        """The rigid switch: relative motion locked at q_ref (default: design)."""
        q_ref = _core.neutral(self.model) if q_ref is None else q_ref
        return _core.lock_relative_motion(self.system, q_ref)


def _value(raw_value, params: set, where: str, source: str):
    if isinstance(raw_value, str):
        if raw_value not in params:
            raise ModelFileError(f"{source}: {where} names unknown parameter '{raw_value}'")
        return raw_value
    return number(raw_value, f"{source}: {where} (a number or a parameter name)")


def _strings(value, where: str) -> list[str]:
    if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
        raise ModelFileError(f"{where}: must be a list of names, got {value!r}")
    return list(value)


def _flag(table: dict, key: str, default: bool, where: str) -> bool:
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise ModelFileError(f"{where}.{key}: must be true or false, got {value!r}")
    return value


def _numbers(value, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise ModelFileError(f"{where}: must be a list of numbers, got {value!r}")
    return np.array([number(x, where) for x in value], dtype=float)


def _param_fields(kind: str) -> list:
    """The fields of a kind that take a number or a parameter name."""
    return [f for f in _KINDS[kind].fields if f.type == _core.FieldType.param]


def _element_keys(entry: dict, table: str, where: str, src: str) -> None:
    """A [[constraint]] or [[force]] entry: its type known and its keys those of that type
    (data/model_keys.toml) or a number field of its kind (a parafoil_aero force: the coefficients)."""
    kinds = {k: v for k, v in settings("model_keys")[table].items() if k != "common"}
    kind = entry.get("type")
    if not isinstance(kind, str) or kind not in kinds:
        raise ModelFileError(f"{src}: {where}: unknown {table} type {kind!r} ({', '.join(kinds)})")
    known = settings("model_keys")[table]["common"] + kinds[kind] + [f.name for f in _param_fields(kind)]
    keys(entry, list(dict.fromkeys(known)), f"{src}: {where} ({kind})")
    spec = settings("model_keys")["element_names"]
    for key in spec["name"]:
        if key in entry:
            text(entry[key], f"{src}: {where}.{key}")
    for key in spec["lists"]:
        if key in entry:
            _strings(entry[key], f"{src}: {where}.{key}")
    if entry.get("atmosphere", "constant") not in spec["atmosphere"]:
        raise ModelFileError(f"{src}: {where}.atmosphere: {entry['atmosphere']!r} is not one of "
                             f"{', '.join(spec['atmosphere'])}")


def load_system(path_or_dict=None, source: str | None = None) -> SystemDescription:
    """Read a model file with its constraints and forces (default: ALEX)."""
    tree = load_model(DATA_DIR / "alex.toml" if path_or_dict is None else path_or_dict, source)
    raw, src = tree.raw, tree.source
    sys = _core.System(tree.model)
    for name, value in check_table(raw.get("parameters", {}), f"{src}: [parameters]", ModelFileError).items():
        sys.add_parameter(name, number(value, f"{src}: parameters.{name}"))
    params = set(sys.parameter_names)
    names = keys(raw.get("inputs", {}), settings("model_keys")["inputs"], f"{src}: [inputs]").get("names", [])
    for name in _strings(names, f"{src}: inputs.names"):
        sys.add_input(name)
    desc = SystemDescription(tree, sys)
    resolver = _Resolver(raw.get("frames", {}), src)

    def site(name, where):
        if not isinstance(name, str) or name not in tree.sites:
            raise ModelFileError(f"{src}: {where} names unknown site {name!r}")
        s = tree.sites[name]
        return desc.body(s.body), s.p

    def design_point(body_index, p):
        if body_index < 0:
            return p
        R, o = tree.design_frames[tree.model.body_names[body_index]]
        return o + R @ p

    def two_sites(entry, where):
        (ba, pa), (bb, pb) = site(entry.get("site_a"), f"{where}.site_a"), site(entry.get("site_b"), f"{where}.site_b")
        return dict(body_a=ba, point_a=pa, body_b=bb, point_b=pb,
                    design_length=float(np.linalg.norm(design_point(ba, pa) - design_point(bb, pb))))

    for k, c in enumerate(tables(raw.get("constraint", []), f"{src}: [[constraint]]")):
        where = f"constraint[{k}] '{c.get('name', '?')}'"
        _element_keys(c, "constraint", where, src)
        if not _flag(c, "enabled", True, f"{src}: {where}"):
            continue
        e = dict(type=c.get("type"), name=text(c.get("name", f"constraint{k}"), f"{src}: {where}.name"),
                 **two_sites(c, where))
        if e["type"] == "distance":
            e["length"] = number(c.get("length", e["design_length"]), f"{src}: {where}.length")
        elif e["type"] == "hinge":
            d = resolver.direction(c.get("axis"), f"{where}.axis")
            to_body = lambda b: d if b < 0 else tree.design_frames[tree.model.body_names[b]][0].T @ d
            e["axis_a"], e["axis_b"] = to_body(e["body_a"]), to_body(e["body_b"])
        desc.add(e, where)

    for k, f in enumerate(tables(raw.get("force", []), f"{src}: [[force]]")):
        where = f"force[{k}]" + (f" '{f['name']}'" if "name" in f else "")
        _element_keys(f, "force", where, src)
        if not _flag(f, "enabled", True, f"{src}: {where}"):
            continue
        kind = f.get("type")
        val = lambda key, default=0.0: _value(f.get(key, default), params, f"{where}.{key}", src)
        # Each number field: the entry's constant or parameter name, else the kind's default.
        numbers = lambda: {p.name: val(p.name, p.default) for p in _param_fields(kind)}
        if kind == "joint_spring_damper":
            for jname in f.get("joints", [f.get("joint")]):
                if jname not in tree.model.body_names:
                    raise ModelFileError(f"{src}: {where} names unknown joint '{jname}'")
                b = tree.model.body_index(jname)
                dofs = f.get("dof", list(range(tree.model.body(b)["nv"])))
                for dof in (dofs if isinstance(dofs, list) else [dofs]):
                    if isinstance(dof, bool) or not isinstance(dof, int):
                        raise ModelFileError(f"{src}: {where}.dof must be an integer or a list of them, got {dofs!r}")
                    desc.add(dict(type=kind, name=f.get("name", f"{jname}_spring_damper_{dof}"), body=b, dof=dof,
                                  **numbers()), where)
        elif kind == "point_spring_damper":
            e = dict(type=kind, name=f.get("name", where), **two_sites(f, where))
            curve = keys(f.get("curve", {}), settings("model_keys")["curve"], f"{src}: {where}.curve")
            e.update(numbers())
            e.update(rest_length=_value(f.get("rest_length", e["design_length"]), params, f"{where}.rest_length", src),
                     tension_only=_flag(f, "tension_only", False, f"{src}: {where}"),
                     curve_x=_numbers(curve.get("x", []), f"{src}: {where}.curve.x"),
                     curve_f=_numbers(curve.get("f", []), f"{src}: {where}.curve.f"))
            desc.add(e, where)
        elif kind == "control_line":
            desc.add(dict(type=kind, name=f.get("name", where), **two_sites(f, where), input=f.get("input", ""),
                          **numbers()), where)
        elif kind in ("parafoil_aero", "apparent_mass"):
            canopy = f.get("canopy", "canopy")
            if canopy not in tree.model.body_names:
                raise ModelFileError(f"{src}: {where} names unknown body '{canopy}'")
            cg_site = tree.site(f.get("canopy_cg", "canopy_cg"))
            e = dict(type=kind, name=f.get("name", kind), canopy=desc.body(canopy), canopy_cg=cg_site.p,
                     canopy_axes=np.eye(3), **numbers())
            if kind == "parafoil_aero":
                e.update(capsule=desc.body(f.get("capsule", "capsule")), delta_l=f.get("delta_l", "delta_l"),
                         delta_r=f.get("delta_r", "delta_r"), gusts=list(f.get("gusts", [])),
                         isa=f.get("atmosphere", "constant") == "isa")
            desc.add(e, where)
        else:
            raise ModelFileError(f"{src}: {where}: unknown force type {kind!r}")
    act = keys(raw.get("actuator", {}), settings("model_keys")["actuator"], f"{src}: [actuator]")
    if _flag(act, "enabled", False, f"{src}: actuator"):
        aval = lambda key: _value(act.get(key, 0.0), params, f"actuator.{key}", src)
        try:
            sys.set_actuator(_strings(act.get("channels", []), f"{src}: actuator.channels"),
                             _flag(act, "lag", False, f"{src}: actuator"), _flag(act, "play", False, f"{src}: actuator"),
                             aval("tau"), aval("delay"), aval("friction"), aval("k_line"))
        except ValueError as e:
            raise ModelFileError(f"{src}: actuator: {e}") from None
    desc.groups = {k: _strings(v, f"{src}: groups.{k}")
                   for k, v in check_table(raw.get("groups", {}), f"{src}: [groups]", ModelFileError).items()}
    desc.parameter_sets = {
        k: {n: number(x, f"{src}: parameter_sets.{k}.{n}")
            for n, x in check_table(v, f"{src}: parameter_sets.{k}", ModelFileError).items()}
        for k, v in check_table(raw.get("parameter_sets", {}), f"{src}: [parameter_sets]", ModelFileError).items()}
    for sname, values in desc.parameter_sets.items():
        for n in values:
            if n not in params:
                raise ModelFileError(f"{src}: parameter_sets.{sname} names unknown parameter '{n}'")
    for gname, names in desc.groups.items():
        for n in names:
            if n not in params:
                raise ModelFileError(f"{src}: groups.{gname} names unknown parameter '{n}'")
    return desc


def alex_system() -> SystemDescription:
    """The built-in ALEX mechanism: tree, loop closures, force elements."""
    return load_system()
