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

# Parameter estimation (output error, filter error) of state-space models.
from .estimation import Estimate, FitResult, Parameters, StateSpaceModel, fit

__all__ = [n for n in dir() if not n.startswith("_")]
