"""The engine-torque events the FMU is driven with: tip-in from closed throttle
(-20 N·m) to 80 N·m and tip-out back, each a linear ramp over 50 ms.

Shared by the pytest suite and the co-simulation master scripts, which run as
separate processes and import this file from their own directory.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The paper's events as the library defines them (`cargo xtask scenarios` writes the table).
PAPER_EVENTS = json.loads((Path(__file__).resolve().parents[2] / "docs" / "paper" / "scenarios" / "events.json").read_text())
COAST_TORQUE: float = PAPER_EVENTS["coast_torque"]  # N·m, closed throttle at about 2500 rpm
DRIVE_TORQUE: float = PAPER_EVENTS["drive_torque"]  # N·m, part throttle at about 2500 rpm
RAMP_START: float = PAPER_EVENTS["start"]  # s
RAMP_DURATION: float = PAPER_EVENTS["shape_time"]  # s, shape B's ramp
STOP_TIME: float = PAPER_EVENTS["stop"]  # s
OUTPUT_INTERVAL = 1e-3  # s, also the masters' communication step

# What the master scripts report, at the start of the ramp and at the end.
REPORTED_REALS = ("speed.engine", "speed.wheels", "torque.finalDrive")
REPORTED_INTEGERS = ("lash.finalDrive.contact", "lash.finalDrive.impacts")


@dataclass(frozen=True)
class TorqueEvent:
    name: str
    initial_torque: float
    final_torque: float

    def engine_torque_at(self, time: float) -> float:
        progress = min(max((time - RAMP_START) / RAMP_DURATION, 0.0), 1.0)
        return self.initial_torque + (self.final_torque - self.initial_torque) * progress

    def input_signals(self) -> np.ndarray:
        """The event as fmpy input: breakpoints joined by linear interpolation."""
        breakpoints = [0.0, RAMP_START, RAMP_START + RAMP_DURATION, STOP_TIME]
        return np.array(
            [(t, self.engine_torque_at(t), 0.0) for t in breakpoints],
            dtype=[("time", np.float64), ("engineTorque", np.float64), ("roadDragTorque", np.float64)],
        )


TIP_IN = TorqueEvent("tip-in", COAST_TORQUE, DRIVE_TORQUE)
TIP_OUT = TorqueEvent("tip-out", DRIVE_TORQUE, COAST_TORQUE)
EVENTS = {event.name: event for event in (TIP_IN, TIP_OUT)}
