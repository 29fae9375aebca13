"""Simulation: the plant, register-level device simulators and SITL/HIL bridges."""
