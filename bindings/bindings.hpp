// Each file of bindings/ binds one part of the core; module.cpp calls them all.
#pragma once

#include <nanobind/nanobind.h>

void bind_multibody(nanobind::module_& m);
void bind_flight(nanobind::module_& m);
void bind_system(nanobind::module_& m);
void bind_equilibrium(nanobind::module_& m);
void bind_reconstruction(nanobind::module_& m);
void bind_serialization(nanobind::module_& m);
void bind_sensors(nanobind::module_& m);
void bind_estimation(nanobind::module_& m);
void bind_interrupt(nanobind::module_& m);
