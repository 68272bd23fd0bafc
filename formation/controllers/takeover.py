"""Leader take-over: a follower that loses its leader replaces it (Section 4.3 of [1]_).

The paper's followers "still continue move to the target" when the leader "crashes or stops
due to hardware failure", but the paper does not say how a follower notices or who takes
over. :class:`TakeOver` is our local rule (errata C6), a supervisor in the simulator's sense:

- *Detection*, from what a follower observes of its own leader: the leader is out of sight
  (it disappeared), or its pose (position and heading) has not changed for
  ``detect_after_s`` seconds.
- *Take-over*: among the followers that lost the same leader, the one nearest to where it
  last saw the leader takes the lost robot's place (its role and its own leader); the others
  re-attach to it, and the lost robot is recorded as following it. With one follower this is
  simply "the follower becomes the leader".

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math

import numpy as np

from formation import numerics
from formation.kinematics import wrap_angle
from formation.sim.protocol import Role

__all__ = ["TakeOver"]


class TakeOver:
    """Detect a failed leader and let its nearest follower take over.

    Parameters
    ----------
    dt : float
        Control period, s.
    detect_after_s : float
        How long a leader must stay still before its followers give it up, s (> 0).
    still_px : float
        Largest movement of the leader's centre, px, over that time that counts as still.
    still_rad : float
        Largest change of the leader's heading, rad, over that time that counts as still (a
        leader turning on the spot is not failed).

    Examples
    --------
    >>> sup = TakeOver(dt=0.1)
    >>> sup.window
    20
    >>> sorted(sup.init_state(1, 2))
    ['count', 'history', 'seen']
    """

    def __init__(self, *, dt, detect_after_s=2.0, still_px=1.0, still_rad=0.05):
        for name, value in (("dt", dt), ("detect_after_s", detect_after_s),
                            ("still_px", still_px), ("still_rad", still_rad)):  # fmt: skip
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"`{name}` must be finite and positive, got {value!r}")
        self.dt, self.detect_after_s = float(dt), float(detect_after_s)
        self.still_px, self.still_rad = float(still_px), float(still_rad)
        self.window = max(1, round(self.detect_after_s / self.dt))

    def init_state(self, n_runs, n_robots):
        """Return the per-run state: each robot's recent view of its leader's pose."""
        return {
            "history": np.zeros((n_runs, n_robots, self.window, 3)),
            "count": np.zeros((n_runs, n_robots), dtype=int),
            "seen": np.zeros((n_runs, n_robots, 2)),
        }

    def lost(self, obs, leader_index, state):
        """Return which robots have lost their leader, shape (runs, robots), and the state."""
        has = leader_index >= 0
        visible = obs.leader_visible & has
        pose = obs.leader_pose
        slot = state["count"] % self.window
        history = state["history"].copy()
        runs, robots = np.nonzero(visible)
        history[runs, robots, slot[runs, robots]] = pose[runs, robots]
        count = np.where(visible, state["count"] + 1, state["count"])
        seen = np.where(visible[..., None], pose[..., :2], state["seen"])
        # A leader is still if every pose of the full window is within the tolerances of the
        # current one. Only a robot that sees its leader, is alive and has a full window can
        # lose it this way, so only those are checked.
        still = np.zeros(has.shape, dtype=bool)
        check = visible & obs.alive & (count >= self.window)
        if check.any():
            runs, robots = np.nonzero(check)
            window, now = history[runs, robots], pose[runs, robots]  # (n, W, 3), (n, 3)
            # The oldest pose first: a leader still moving is more than still_px from it, and
            # one distance above the tolerance settles the maximum below.
            oldest = window[np.arange(len(runs)), count[runs, robots] % self.window]
            near = (
                numerics.hypot(oldest[:, 0] - now[:, 0], oldest[:, 1] - now[:, 1]) <= self.still_px
            )
            if near.any():
                window, now = window[near], now[near]
                moved = np.max(numerics.hypot(window[..., 0] - now[:, None, 0],
                                        window[..., 1] - now[:, None, 1]), axis=-1)  # fmt: skip
                turned = np.max(np.abs(wrap_angle(window[..., 2] - now[:, None, 2])), axis=-1)
                still[runs[near], robots[near]] = (moved <= self.still_px) & (
                    turned <= self.still_rad
                )
        lost = has & obs.alive & (~visible | still)
        return lost, {"history": history, "count": count, "seen": seen}

    def __call__(self, obs, roles, leader_index, state):
        """Return ``(roles, leader_index, state)`` after any take-over this step."""
        lost, state = self.lost(obs, leader_index, state)
        if not lost.any():
            return roles, leader_index, state
        roles, leader_index = roles.copy(), leader_index.copy()
        count = state["count"].copy()
        n = roles.shape[1]
        xy = obs.pose[..., :2]
        for m in range(n):
            cand = lost & (leader_index == m)
            runs = np.nonzero(cand.any(axis=1))[0]
            if runs.size == 0:
                continue
            dist = np.where(cand, numerics.hypot(*(xy - state["seen"]).transpose(2, 0, 1)), np.inf)
            star = np.argmin(dist[runs], axis=1)
            followers_of_m = leader_index[runs] == m
            leader_index[runs] = np.where(followers_of_m, star[:, None], leader_index[runs])
            roles[runs, star] = roles[runs, m]
            leader_index[runs, star] = leader_index[runs, m]
            roles[runs, m] = Role.FOLLOWER
            leader_index[runs, m] = star
            count[runs] = np.where(followers_of_m, 0, count[runs])
            # Handled: the re-attached siblings now follow the heir, not a lost robot (without
            # this a later m would hand the lead on again and scatter the subtree).
            lost[runs] &= ~followers_of_m
            count[runs, m] = 0
        return roles, leader_index, {**state, "count": count}
