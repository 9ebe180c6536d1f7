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
# The multibody functions, with ModelError naming a malformed argument (alexcore.multibody).
from .multibody import (aba, body_jacobian, crba, difference, forward_kinematics, integrate, kinetic_energy,
                        momentum, neutral, nonlinear_effects, normalize, point_acceleration, point_jacobian,
                        point_position, point_velocity, potential_energy, rnea, tangent_map)
from .multibody import aba_derivatives, rnea_derivatives
from .model import ModelDescription, ModelFileError, alex_model, alex_model_description, load_model, to_mjcf
from .system import SystemDescription, alex_system, load_system

# Flight-path reconstruction in the core (docs/reconstruction.md); model and system files in the
# C++ text format (serialize_model): Model.save / Model.load; sensor model and Dryden turbulence.
from ._core import FlightPathReconstruction, ReconstructionOptions, reconstruct_flight_path
from ._core import deserialize_model, read_model_file, serialize_model
from ._core import deserialize_system, read_system_file, serialize_system
from ._core import CameraModel, SensorConfig, dryden_scales, measure
from .model import load_model_text, save_model_text

# Parameter estimation (output error, filter error) of state-space models.
from .estimation import Estimate, FitResult, Parameters, StateSpaceModel, fit

# Pinocchio-style conveniences on the C++ Model.
Model.create_data = lambda self: Data(self)
Model.to_mjcf = lambda self, path=None, **kw: to_mjcf(self, path, **kw)
Model.save = lambda self, path: save_model_text(self, path)
Model.load = staticmethod(load_model_text)

# The names of the submodules that load heavy libraries, imported on first use.
_LAZY = {
    # Flight records and their figures (docs/records.md).
    "records": ["Maneuver", "Record", "RecordError", "load_mapping", "read_csv_mapped", "read_record",
                "record_files", "require_channels", "validate_record", "write_record"],
    "plots": ["plot_inputs", "plot_record_figure", "plot_relative_motion", "plot_sensors"],
    # Camera model and video tracking (docs/video.md).
    "camera": ["Camera", "CanopyFix", "markers_from_record_meta", "pixels_from_relative_pose", "relative_motion",
               "rotation_rpy"],
    "video": ["COASTED", "LOST", "TRACKED", "ColorBlobDetector", "track"],
    "reconstruction": ["Reconstruction", "reconstruct", "reconstruction_options", "write_reconstruction"],
    # Maneuver cards, the effect library, synthetic records and the section-10 studies (docs/cards.md,
    # docs/effects.md, docs/studies.md).
    "cards": ["Card", "CardError", "card_names", "inputs_from_record", "load_card"],
    "effects": ["Effect", "EffectError", "EffectRangeWarning", "effect_library", "measurement_effects",
                "parse_effects", "process_effects"],
    "flightsim": ["simulate_record", "write_simulation"],
    "studies": ["run_study"],
    # Sensor model and Dryden turbulence (docs/sensors.md).
    "sensors": ["SENSOR_CHANNELS", "camera_model", "dryden_psd", "measure_trajectory", "plot_turbulence_spectra",
                "record_meta_template", "sensor_config", "sensor_table", "turbulence_series", "video_dropouts"],
}
_LAZY_NAMES = {name: module for module, names in _LAZY.items() for name in names}

__all__ = [n for n, v in globals().items() if not n.startswith("_") and not isinstance(v, _ModuleType)] + \
    list(_LAZY_NAMES)


def __getattr__(name):
    if name in _LAZY:
        return _importlib.import_module(f".{name}", __name__)
    if name not in _LAZY_NAMES:
        raise AttributeError(f"module 'alexcore' has no attribute {name!r}")
    value = getattr(_importlib.import_module(f".{_LAZY_NAMES[name]}", __name__), name)
    globals()[name] = value   # the next access is a plain module attribute
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY) | set(_LAZY_NAMES))
