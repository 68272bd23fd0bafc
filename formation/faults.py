"""Faults injected into a simulation: sensors that drop out, read NaN or stick, actuators that
saturate, robots that fail.

A :class:`Fault` names a robot, a time window and what goes wrong; a tuple of them goes into
:class:`formation.sim.SimConfig` (``faults=``), and the simulator applies them every control
step to every run of the batch. What each kind does:

- ``"sensor-dropout"``: the reading is lost: it is marked invalid and set to the maximum
  range, the same convention as :class:`formation.sensors.SensorModel`'s random dropout;
- ``"sensor-nan"``: the sensor returns NaN. The simulator's sensor interface does what a
  careful driver does: it marks every non-finite reading invalid, sets it to the maximum
  range and counts it (``nonfinite_readings`` in the summary), so no NaN ever reaches a
  controller or a state;
- ``"sensor-stuck"``: the sensor keeps returning the value it read at the fault's onset,
  marked valid (a stuck sensor does not know it is stuck);
- ``"actuator-saturation"``: the robot's actuators reach only ``level`` times the limits
  ``v_max`` and ``omega_max``, whatever the controller commands (a weak battery, a worn motor);
- ``"robot-failure"``: the robot stops for good (``mode="stop"``, still an obstacle and still
  seen) or vanishes (``mode="disappear"``) at ``start_s``; a failed leader counts as
  ``leader_failed``, a failed follower leaves the rest of the formation to go on.

Every onset is an event (kind ``"fault"``) in the ``events`` of :class:`formation.sim.SimResult`,
and the summary counts the faults that began in each run (``faults_injected``).
"""

import math
from dataclasses import dataclass

__all__ = ["FAULT_KINDS", "Fault"]

#: The kinds of fault the simulator injects.
FAULT_KINDS = (
    "sensor-dropout",
    "sensor-nan",
    "sensor-stuck",
    "actuator-saturation",
    "robot-failure",
)

_SENSOR_KINDS = FAULT_KINDS[:3]


@dataclass(frozen=True)
class Fault:
    """One fault of one robot over a time window, in every run of a batch or in some.

    Parameters
    ----------
    kind : str
        One of :data:`FAULT_KINDS`.
    robot : int
        Index of the robot, ``>= 0`` (0 is the formation's leader); checked against the
        formation when the simulation starts.
    start_s : float
        Onset, s, finite and ``>= 0``.
    end_s : float
        End, s, ``> start_s``; ``inf`` (the default) for a permanent fault. A robot failure is
        always permanent.
    sensor : int or None
        For the sensor kinds, the index of the sensor (0 left, 1 front, 2 right with the
        default layout); None for every sensor of the robot. Must be None for other kinds.
    level : float
        For ``"actuator-saturation"``, the fraction of ``v_max`` and ``omega_max`` the
        actuators still reach, in ``[0, 1]``.
    mode : {"stop", "disappear"}
        For ``"robot-failure"``, what the failed robot does.
    runs : tuple of int or None
        Indices of the runs of the batch the fault happens in; None (the default) for every
        run. Lets one batch compare a faulty run with a healthy one.

    Raises
    ------
    ValueError
        On an unknown kind or mode, a negative or non-integer robot or sensor index, a
        non-finite or negative onset, an empty window, a ``level`` outside ``[0, 1]``, or a
        ``sensor`` given for a kind that has none, or ``runs`` not a tuple of non-negative
        integers.

    Examples
    --------
    >>> Fault("sensor-stuck", robot=1, start_s=5.0, sensor=1).describe()
    'sensor-stuck front'
    >>> Fault("actuator-saturation", robot=0, level=1.5)
    Traceback (most recent call last):
    ...
    ValueError: `level` must be in [0, 1], got 1.5
    """

    kind: str
    robot: int
    start_s: float = 0.0
    end_s: float = math.inf
    sensor: int | None = None
    level: float = 1.0
    mode: str = "stop"
    runs: tuple | None = None

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"`kind` must be one of {FAULT_KINDS}, got {self.kind!r}")
        for name in ("robot", "sensor"):
            value = getattr(self, name)
            if name == "sensor" and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"`{name}` must be a non-negative integer, got {value!r}")
        if not (isinstance(self.start_s, int | float) and math.isfinite(self.start_s)
                and self.start_s >= 0):  # fmt: skip
            raise ValueError(f"`start_s` must be finite and >= 0, got {self.start_s!r}")
        if not (isinstance(self.end_s, int | float) and self.end_s > self.start_s):
            raise ValueError(f"`end_s` must be later than `start_s`, got {self.end_s!r}")
        if self.kind == "robot-failure" and self.end_s != math.inf:
            raise ValueError(f"`end_s` of a robot failure must be inf, got {self.end_s!r}")
        if self.sensor is not None and self.kind not in _SENSOR_KINDS:
            raise ValueError(f"`sensor` must be None for a {self.kind!r} fault, got {self.sensor}")
        if not (isinstance(self.level, int | float) and 0.0 <= self.level <= 1.0):
            raise ValueError(f"`level` must be in [0, 1], got {self.level!r}")
        if self.mode not in ("stop", "disappear"):
            raise ValueError(f"`mode` must be 'stop' or 'disappear', got {self.mode!r}")
        if self.runs is not None:
            ok = isinstance(self.runs, tuple) and all(
                isinstance(r, int) and not isinstance(r, bool) and r >= 0 for r in self.runs
            )
            if not ok:
                raise ValueError(
                    f"`runs` must be None or a tuple of non-negative integers, got {self.runs!r}"
                )

    @property
    def is_sensor_fault(self) -> bool:
        """Whether the fault acts on readings."""
        return self.kind in _SENSOR_KINDS

    def active(self, t) -> bool:
        """Whether the fault acts at time ``t``, s (``start_s <= t < end_s``, to 1e-9 s)."""
        return self.start_s - 1e-9 <= t < self.end_s - 1e-9

    def describe(self, sensor_names=("left", "front", "right")) -> str:
        """A one-line description for the events table, e.g. ``"sensor-stuck front"``."""
        if self.is_sensor_fault:
            which = "all sensors" if self.sensor is None else (
                sensor_names[self.sensor] if self.sensor < len(sensor_names)
                else f"sensor {self.sensor}"
            )  # fmt: skip
            return f"{self.kind} {which}"
        if self.kind == "actuator-saturation":
            return f"{self.kind} at {self.level:g} of the limits"
        return f"{self.kind} ({self.mode})"
