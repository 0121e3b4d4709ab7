"""Frequency-domain impedance analysis with python-control.

- :mod:`~impedlib.frequency.impedance`: Z(s) and Y(s) of mass-spring-dampers and RLC circuits, the
  force-voltage analogy, phasors, magnitude and phase, natural frequency, damping ratio, resonance;
- :mod:`~impedlib.frequency.passivity`: positive realness and the stability of coupled ports;
- :mod:`~impedlib.frequency.ports`: the port impedance a robot presents under a controller;
- :mod:`~impedlib.frequency.virtual_wall`: the sampled virtual wall of haptics.

Everything returns python-control objects (:class:`control.TransferFunction`) so that what a student learns
carries over to the wider ecosystem, and every system gets an explicit ``name`` (python-control's automatic
names are numbered and differ from run to run). Frequencies are in rad/s everywhere. Bode figures are drawn
by :func:`impedlib.plotting.plot_bode`.

Examples
--------
>>> from impedlib.frequency import impedance, is_positive_real
>>> bool(is_positive_real(impedance(1.0, 0.5, 10.0)))
True
"""

from __future__ import annotations

from .impedance import (
    admittance,
    capacitor,
    damping_ratio,
    electrical_impedance,
    electrical_to_mechanical,
    impedance,
    inductor,
    magnitude_phase,
    mechanical_to_electrical,
    natural_frequency,
    parallel,
    phasor,
    resistor,
    resonance,
    series,
    velocity_admittance,
)
from .passivity import CoupledStabilityResult, PositiveRealResult, coupled_stability, is_positive_real
from .ports import controller_port_impedance, interaction_port, task_port_impedance
from .virtual_wall import (
    VirtualWallSimulation,
    simulate_virtual_wall,
    virtual_wall_energy,
    virtual_wall_is_passive,
    virtual_wall_max_stiffness,
)

__all__ = [
    "admittance",
    "velocity_admittance",
    "impedance",
    "resistor",
    "inductor",
    "capacitor",
    "series",
    "parallel",
    "electrical_impedance",
    "mechanical_to_electrical",
    "electrical_to_mechanical",
    "phasor",
    "magnitude_phase",
    "natural_frequency",
    "damping_ratio",
    "resonance",
    "PositiveRealResult",
    "is_positive_real",
    "interaction_port",
    "CoupledStabilityResult",
    "coupled_stability",
    "virtual_wall_is_passive",
    "virtual_wall_max_stiffness",
    "virtual_wall_energy",
    "VirtualWallSimulation",
    "simulate_virtual_wall",
    "controller_port_impedance",
    "task_port_impedance",
]
