"""alexcore: flight mechanics of parafoil-load systems.

The numbers are crunched in the C++ core (``alexcore._core``); this package
does configuration, I/O, orchestration and plots. The multibody API mirrors
Pinocchio's: ``data = model.create_data()``, ``rnea(model, data, q, v, a)``.
"""
from ._core import (Data, InputTable, Model, ModelBuilder, ModelError, SimulationError, SimulationOptions, System,
                    lock_relative_motion, simulate_dae)
# The multibody functions, with ModelError naming a malformed argument (alexcore.multibody).
from .multibody import (aba, body_jacobian, crba, difference, forward_kinematics, integrate, kinetic_energy,
                        momentum, neutral, nonlinear_effects, normalize, point_acceleration, point_jacobian,
                        point_position, point_velocity, potential_energy, rnea, tangent_map)
from .model import ModelDescription, ModelFileError, alex_model, alex_model_description, load_model, to_mjcf
from .system import SimulationResult, SystemDescription, alex_system, load_system

# Flight records and their figures (docs/records.md).
from .records import (Maneuver, Record, RecordError, load_mapping, read_csv_mapped, read_record, record_files,
                      require_channels, validate_record, write_record)
from .plots import plot_inputs, plot_record_figure, plot_relative_motion, plot_sensors

# Camera model and video tracking (docs/video.md).
from .camera import (Camera, CanopyFix, markers_from_record_meta, pixels_from_relative_pose, relative_motion,
                     rotation_rpy)
from .video import COASTED, LOST, TRACKED, ColorBlobDetector, track

# Flight-path reconstruction: EKF + RTS smoother (docs/reconstruction.md).
from ._core import FlightPathReconstruction, ReconstructionOptions, reconstruct_flight_path
from .reconstruction import Reconstruction, reconstruct, reconstruction_options, write_reconstruction

# Maneuver cards, the effect library, synthetic records and the section-10 studies (docs/cards.md,
# docs/effects.md, docs/studies.md).
from .cards import Card, CardError, card_names, inputs_from_record, load_card
from .effects import (Effect, EffectError, EffectRangeWarning, effect_library, measurement_effects, parse_effects,
                      process_effects)
from .flightsim import simulate_record, write_simulation
from .studies import run_study

# Model files in the C++ text format (serialize_model): Model.save / Model.load.
from ._core import deserialize_model, read_model_file, serialize_model
from ._core import deserialize_system, read_system_file, serialize_system
from .model import load_model_text, save_model_text

# Sensor model and Dryden turbulence (docs/sensors.md).
from ._core import CameraModel, SensorConfig, dryden_scales, measure
from .sensors import (SENSOR_CHANNELS, camera_model, dryden_psd, measure_trajectory, plot_turbulence_spectra,
                      record_meta_template, sensor_config, sensor_table, turbulence_series, video_dropouts)

__version__ = "0.1.0"

# Pinocchio-style conveniences on the C++ Model.
Model.create_data = lambda self: Data(self)
Model.to_mjcf = lambda self, path=None, **kw: to_mjcf(self, path, **kw)
Model.save = lambda self, path: save_model_text(self, path)
Model.load = staticmethod(load_model_text)

# Parameter estimation (output error, filter error) of state-space models.
from .estimation import Estimate, FitResult, Parameters, StateSpaceModel, fit

__all__ = [n for n in dir() if not n.startswith("_")]
