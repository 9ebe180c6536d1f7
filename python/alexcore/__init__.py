"""alexcore: flight mechanics of parafoil-load systems.

The numbers are crunched in the C++ core (``alexcore._core``); this package
does configuration, I/O, orchestration and plots. The multibody API mirrors
Pinocchio's: ``data = model.create_data()``, ``rnea(model, data, q, v, a)``.
"""
from ._core import (Data, Model, ModelBuilder, ModelError, SimulationError, aba, body_jacobian,
                    crba, difference, forward_kinematics, integrate, kinetic_energy, momentum,
                    neutral, nonlinear_effects, normalize, point_acceleration, point_jacobian,
                    point_position, point_velocity, potential_energy, rnea, tangent_map)
from .model import ModelDescription, ModelFileError, alex_model, alex_model_description, load_model, to_mjcf

__version__ = "0.1.0"

# Pinocchio-style conveniences on the C++ Model.
Model.create_data = lambda self: Data(self)
Model.to_mjcf = lambda self, path=None, **kw: to_mjcf(self, path, **kw)

__all__ = [n for n in dir() if not n.startswith("_")]

# Model files in the C++ text format (serialize_model): Model.save / Model.load.
from ._core import deserialize_model, read_model_file, serialize_model  # noqa: E402
from .model import load_model_text, save_model_text  # noqa: E402

Model.save = lambda self, path: save_model_text(self, path)
Model.load = staticmethod(load_model_text)
__all__ = [n for n in dir() if not n.startswith("_")]
