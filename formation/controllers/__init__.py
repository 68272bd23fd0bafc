"""Controllers: the paper's fuzzy leaders and followers, PID (Eqs 24-26) and baselines.

One module per concept: ``common`` (output scaling, arbitration, shared helpers), ``leader``,
``follower``, ``takeover`` (the leader-failure rule), ``pid`` (Ziegler-Nichols and the discrete
PID) and ``design`` (assembling controllers by kind, every value of the simulation's
configuration passed on). Controllers see the simulator's configuration and protocol
(``formation.sim.config``, ``formation.sim.protocol``), never its loop. This module re-exports
their public names.
"""

from formation.controllers.common import (
    Arbitration,
    OutputScaling,
    goal_heading_error,
    hold_dropped,
    leader_ranges,
    paper_scaling,
)
from formation.controllers.design import (
    FOLLOWER_KINDS,
    LEADER_KINDS,
    ControllerSet,
    PIDDesign,
    make_controllers,
    ziegler_nichols_design,
)
from formation.controllers.follower import (
    DOKFollower,
    FuzzyFollower,
    PIDFollower,
    formation_errors,
    obstacle_ranges,
)
from formation.controllers.leader import FuzzyLeader, PIDLeader, avoidance_error, turn_side
from formation.controllers.pid import (
    LoopModel,
    PIDGains,
    closed_loop,
    pid_init,
    pid_step,
    ultimate_gain,
    ziegler_nichols,
)
from formation.controllers.takeover import TakeOver

# The follower's formation-keeping rule base moved to formation.fuzzy.paper (beside the paper's
# own); re-exported here for one release.
from formation.fuzzy.paper import FORMATION_KINDS, formation_flc, formation_parameters

__all__ = [
    "FOLLOWER_KINDS",
    "FORMATION_KINDS",
    "LEADER_KINDS",
    "Arbitration",
    "ControllerSet",
    "DOKFollower",
    "FuzzyFollower",
    "FuzzyLeader",
    "LoopModel",
    "OutputScaling",
    "PIDDesign",
    "PIDFollower",
    "PIDGains",
    "PIDLeader",
    "TakeOver",
    "avoidance_error",
    "closed_loop",
    "formation_errors",
    "formation_flc",
    "formation_parameters",
    "goal_heading_error",
    "hold_dropped",
    "leader_ranges",
    "make_controllers",
    "obstacle_ranges",
    "paper_scaling",
    "pid_init",
    "pid_step",
    "turn_side",
    "ultimate_gain",
    "ziegler_nichols",
    "ziegler_nichols_design",
]
