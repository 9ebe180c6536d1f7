"""alexcore: flight mechanics of parafoil-load systems.

The numbers are crunched in the C++ core (``alexcore._core``); this package
does configuration, I/O, orchestration and plots. The multibody API mirrors
Pinocchio's: ``data = model.create_data()``, ``rnea(model, data, q, v, a)``.

``import alexcore`` loads the core and the model files only; the rest (records
and pandas, plots and matplotlib, video and OpenCV, ...) is imported on first
use of one of its names (PEP 562), so a script that calls ``rnea`` pays for none of it.
"""
import importlib as _importlib
from types import ModuleType as _ModuleType

from ._core import (Data, InputTable, Model, ModelBuilder, ModelError, SimulationError, SimulationOptions, System,
                    Trajectory, lock_relative_motion, simulate_dae)
from ._version import __version__
# The multibody functions, with ModelError naming a malformed argument (alexcore.mechanics.multibody).
from .mechanics.multibody import (aba, body_jacobian, crba, difference, forward_kinematics, integrate, kinetic_energy,
                        momentum, neutral, nonlinear_effects, normalize, point_acceleration, point_jacobian,
                        point_position, point_velocity, potential_energy, rnea, tangent_map)
from .mechanics.multibody import aba_derivatives, rnea_derivatives
from .mechanics.model import ModelDescription, ModelFileError, alex_model, alex_model_description, load_model, to_mjcf
from .mechanics.system import SystemDescription, alex_system, load_system

# Flight-path reconstruction in the core (docs/reconstruction.md); model and system files in the
# C++ text format (serialize_model): Model.save / Model.load; sensor model and Dryden turbulence.
from ._core import FlightPathReconstruction, ReconstructionOptions, reconstruct_flight_path
from ._core import deserialize_model, read_model_file, serialize_model
from ._core import deserialize_system, read_system_file, serialize_system
from ._core import CameraModel, SensorConfig, dryden_scales, measure
from .mechanics.model import load_model_text, save_model_text

# Parameter estimation (output error, filter error) of state-space models.
from .fitting.estimation import Estimate, FitResult, Parameters, StateSpaceModel, fit

# Pinocchio-style conveniences on the C++ Model.
Model.create_data = lambda self: Data(self)
Model.to_mjcf = lambda self, path=None, **kw: to_mjcf(self, path, **kw)
Model.save = lambda self, path: save_model_text(self, path)
Model.load = staticmethod(load_model_text)

# The modules that load heavy libraries, by stage, and their names, imported on first use.
_LAZY = {
    # Records: flight records, maneuver cards, the sensor model and Dryden turbulence, synthetic
    # records (docs/records.md, docs/cards.md, docs/sensors.md).
    "records.record": ["Maneuver", "Record", "RecordError", "load_mapping", "read_csv_mapped", "read_record",
                       "record_files", "require_channels", "validate_record", "write_record"],
    "records.cards": ["Card", "CardError", "card_names", "inputs_from_record", "load_card"],
    "records.sensors": ["SENSOR_CHANNELS", "dryden_psd", "measure_trajectory",
                        "record_meta_template", "sensor_config", "sensor_table", "turbulence_series", "video_dropouts"],
    "records.synthetic": ["simulate_record", "write_simulation"],
    # Mechanics: the effect library and the section-10 studies (docs/effects.md, docs/studies.md).
    "mechanics.effects": ["Effect", "EffectError", "EffectRangeWarning", "effect_library", "measurement_effects",
                          "parse_effects", "process_effects"],
    "mechanics.studies": ["run_study"],
    # Reconstruction: the camera model, video tracking (docs/video.md), the flight path (docs/reconstruction.md).
    "reconstruction.camera": ["Camera", "CanopyFix", "markers_from_record_meta", "pixels_from_relative_pose",
                              "relative_motion", "rotation_rpy"],
    "reconstruction.video": ["COASTED", "LOST", "TRACKED", "ColorBlobDetector", "track"],
    "reconstruction.flight_path": ["Reconstruction", "reconstruct", "reconstruction_options", "write_reconstruction"],
    # Reports: figures.
    "reports.records": ["plot_inputs", "plot_record_figure", "plot_relative_motion", "plot_sensors"],
    "reports.turbulence": ["plot_turbulence_spectra"],
}
_LAZY_NAMES = {name: module for module, names in _LAZY.items() for name in names}
_STAGES = {module.split(".")[0] for module in _LAZY}

__all__ = [n for n, v in globals().items() if not n.startswith("_") and not isinstance(v, _ModuleType)] + \
    list(_LAZY_NAMES)


def __getattr__(name):
    if name in _STAGES:
        return _importlib.import_module(f".{name}", __name__)
    if name not in _LAZY_NAMES:
        raise AttributeError(f"module 'alexcore' has no attribute {name!r}")
    value = getattr(_importlib.import_module(f".{_LAZY_NAMES[name]}", __name__), name)
    globals()[name] = value   # the next access is a plain module attribute
    return value


def __dir__():
    return sorted(set(globals()) | _STAGES | set(_LAZY_NAMES))
