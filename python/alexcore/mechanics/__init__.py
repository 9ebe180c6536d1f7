"""Mechanics: the model and its simulation. model (model files, the C++ Model tree, docs/model-format.md),
system (loop constraints, force elements, parameters, the DAE), multibody (Pinocchio's algorithms),
mjcf (MuJoCo export), modes (steady states and linear modes), effects (the effect library,
docs/effects.md), flight (Flight: the flying ALEX with its effects and glide trim, docs/flight.md),
studies (the paper's section-10 studies, docs/studies.md)."""
