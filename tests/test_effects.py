"""The effect library: registry against the reference sheet and the dev truth files, the
--effects parser's errors and warnings, the process/measurement split."""
import json
import re
import warnings

import pytest

from alexcore.mechanics.effects import (SIDES, Effect, EffectError, EffectRangeWarning, effect_library,
                                        measurement_effects, parse_effects, process_effects)


def _sheet_section5(shared):
    """(id, side) of each row of the sheet's section-5 table."""
    text = (shared / "alex-reference" / "README.md").read_text()
    section = text[text.index("## 5."):]
    return re.findall(r"^\| `(\w+)` \| (process|measurement) \|", section, flags=re.M)


def test_registry_holds_the_sheets_ten_effects(shared):
    rows = _sheet_section5(shared)
    assert len(rows) == 10
    lib = effect_library()
    assert [name for name, _ in rows] == list(lib)
    for name, side in rows:
        assert lib[name]["side"] == side, name


def test_every_parameter_is_complete_and_its_default_plausible():
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # a default outside its own range would warn
        for name, spec in effect_library().items():
            assert spec["side"] in SIDES and spec["model"], name
            assert spec["params"], name
            for key, p in spec["params"].items():
                assert {"default", "unit", "range", "valid", "about"} <= set(p), (name, key)
                lo, hi = p["range"]
                assert p["valid"][0] <= lo < hi <= p["valid"][1] or p.get("magnitude"), (name, key)
            e = Effect(name)
            assert e.params == {k: p["default"] for k, p in spec["params"].items()}


def test_sheet_defaults(shared):
    """Spot checks against the sheet's section-5 defaults."""
    assert Effect("turbulence").params == {"w20_ms": 7.7}
    assert Effect("actuator_lag").params == {"tau_s": 0.3, "delay_s": 0.1}
    assert Effect("camera_misalignment").params == {"droll_deg": 2.0, "dpitch_deg": -3.0, "dyaw_deg": 2.0}
    assert Effect("imu_bias").params == {"gyro_x": 0.010, "gyro_y": -0.008, "gyro_z": 0.012,
                                              "accel_x": 0.15, "accel_y": -0.10, "accel_z": 0.20}
    assert Effect("lens_distortion").params == {"k1": -0.20, "k2": 0.04}


def test_dev_truth_effects_are_known(shared):
    truths = sorted((shared / "flight-data" / "dev").glob("*.truth.json"))
    assert len(truths) == len(sorted((shared / "flight-data" / "dev").glob("*.csv"))) >= 10
    seen, foreign = set(), set()
    lib = effect_library()
    for path in truths:
        for entry in json.loads(path.read_text())["effects"]:
            # The independent simulator names some parameters its own way (apparent_mass:
            # arc_ratio, thickness_ratio, tau_s for a_star, t_star and the fixed 0.02 s lag;
            # imu_bias: two 3-vectors for the six components).
            ours = {k: v for k, v in entry["params"].items() if k in lib[entry["name"]]["params"]}
            foreign |= {f"{entry['name']}.{k}" for k in entry["params"] if k not in ours}
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                (e,) = parse_effects([{"name": entry["name"], "params": ours}])
            assert e.side == entry["side"], path.name
            assert {k: e.params[k] for k in ours} == ours
            seen.add(e.name)
    assert foreign == {"apparent_mass.arc_ratio", "apparent_mass.thickness_ratio", "apparent_mass.tau_s",
                       "imu_bias.gyro_rad_s", "imu_bias.accel_m_s2"}
    assert seen == set(effect_library())   # the dev README: pairs for every effect of the library


def test_parse_forms():
    effects = parse_effects(["actuator_lag:tau_s=0.2, delay_s=0", "imu_bias", "steady_wind:from_deg=90"])
    assert [e.name for e in effects] == ["actuator_lag", "imu_bias", "steady_wind"]
    assert effects[0].params == {"tau_s": 0.2, "delay_s": 0.0}
    assert effects[2].params == {"speed_ms": 4.0, "from_deg": 90.0}
    assert parse_effects("turbulence:w20_ms=12")[0].params == {"w20_ms": 12.0}
    assert parse_effects(None) == [] and parse_effects([]) == []
    assert effects[0].to_dict() == {"name": "actuator_lag", "params": {"tau_s": 0.2, "delay_s": 0.0},
                                    "side": "process"}


@pytest.mark.parametrize("spec, message", [
    ("wind", r"unknown effect 'wind' \(known: turbulence, steady_wind"),
    ("actuator_lag:tau=0.3", r"effect 'actuator_lag': unknown parameter\(s\) 'tau' \(known: tau_s, delay_s\)"),
    ("actuator_lag:tau_s=fast", r"parameter 'tau_s' = 'fast' is not a number"),
    ("actuator_lag:tau_s", r"'tau_s' is not param=value"),
    ("actuator_lag:tau_s=0.2,tau_s=0.3", r"parameter 'tau_s' given twice"),
    (":tau_s=0.2", r"no effect id"),
    ("actuator_lag:tau_s=-0.1", r"'tau_s' = -0.1 s is outside the valid bounds"),
    ("steady_wind:speed_ms=nan", r"'speed_ms' = nan"),
    (["imu_bias", "imu_bias:gyro_x=0.01"], r"effect 'imu_bias' given more than once"),
    ([{"name": "turbulence", "params": {"w20": 7.7}}], r"unknown parameter\(s\) 'w20'"),
])
def test_parse_errors_name_the_effect_or_parameter(spec, message):
    with pytest.raises(EffectError, match=message):
        parse_effects(spec)


def test_out_of_range_warns_but_is_kept():
    with pytest.warns(EffectRangeWarning, match=r"'w20_ms' = 30 m/s lies outside the plausible range"):
        (e,) = parse_effects("turbulence:w20_ms=30")
    assert e.params["w20_ms"] == 30.0
    with pytest.warns(EffectRangeWarning, match=r"\|value\| in \[0.002, 0.02\]"):
        parse_effects("imu_bias:gyro_z=0.05")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_effects("imu_bias:gyro_z=-0.015")      # a negative bias of plausible magnitude


def test_process_and_measurement_split():
    spec = ["imu_bias", "turbulence", "lens_distortion", "actuator_lag"]
    assert [e.name for e in process_effects(spec)] == ["turbulence", "actuator_lag"]
    assert [e.name for e in measurement_effects(spec)] == ["imu_bias", "lens_distortion"]
    assert all(isinstance(e, Effect) for e in process_effects(spec))
    sides = {e.name: e.side for e in parse_effects(list(effect_library()))}
    assert sum(s == "measurement" for s in sides.values()) == 3


def test_cpp_sensor_parameters_are_the_registrys_measurement_parameters():
    """The fit's measurement-side parameters (C++ flight_output_simulator.cpp) are named by the registry."""
    from alexcore import _core
    registry = [f"{name}.{k}" for name, spec in effect_library().items() if spec["side"] == "measurement"
                for k in spec["params"]]
    assert list(_core.sensor_parameter_names()) == registry


def test_each_process_patch_makes_a_model_that_loads_with_the_effects_values():
    import tomllib

    from alexcore.mechanics.flight import apply_process_effects
    from alexcore.mechanics.model import DATA_DIR
    from alexcore.mechanics.system import load_system
    nominal = tomllib.loads((DATA_DIR / "alex.toml").read_text())
    assert apply_process_effects(nominal, parse_effects(["imu_bias", "lens_distortion"])) == nominal
    for e in process_effects(list(effect_library())):
        raw = apply_process_effects(nominal, [e])
        if e.patch.get("gusts"):
            assert raw == nominal, e.name   # it acts through the gust inputs
            continue
        system = load_system(raw, e.name).system
        values = dict(zip(system.parameter_names, system.parameter_values))
        assert {k: values[f"{e.name}.{k}"] for k in e.params} == e.params, e.name


def test_a_patch_path_the_model_file_lacks_is_named():
    from alexcore.mechanics.flight import apply_process_effects
    with pytest.raises(ValueError, match=r"effect 'actuator_lag': the model file has no 'actuator.enabled'"):
        apply_process_effects({"parameters": {"actuator_lag.tau_s": 0.3, "actuator_lag.delay_s": 0.1}},
                              ["actuator_lag"])
    with pytest.raises(ValueError, match=r"effect 'steady_wind': the model file has no parameter 'steady_wind"):
        apply_process_effects({"parameters": {}}, ["steady_wind"])


def test_the_diagnosis_candidates_are_the_registrys_effects():
    """Every effect is a candidate (the dev records have a pair for each); the loader refuses a
    candidate that is not in the registry."""
    from alexcore.diagnosis.settings import ALL_EFFECTS
    assert sorted(ALL_EFFECTS) == sorted(effect_library())
