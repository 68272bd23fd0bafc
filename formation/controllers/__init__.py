"""Controllers: the paper's fuzzy leaders and followers, PID (Eqs 24-26) and baselines."""

from formation.controllers.pid import (
    LoopModel,
    PIDGains,
    closed_loop,
    pid_init,
    pid_step,
    ultimate_gain,
    ziegler_nichols,
)

__all__ = [
    "LoopModel",
    "PIDGains",
    "closed_loop",
    "pid_init",
    "pid_step",
    "ultimate_gain",
    "ziegler_nichols",
]
