"""The segment world: a rectangular area with walls, solid circles and solid polygons.

Section 4 of [1]_ describes a pixel-based simulator: a 500 x 450 px area bounded by walls, at
1.8 px per cm, with obstacles, range sensors of 300 px and disc robots of 35 px diameter. The
paper gives no coordinates. :class:`World` holds one such world: the area
``[0, width] x [0, height]`` (its boundary walls are implicit), interior walls as polylines,
solid circles and solid polygons (rectangles and ellipses are stored as polygons). Frame: x to
the right, y up, angles counter-clockwise from +x, lengths in pixels.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
"""

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

__all__ = ["FormationDefaults", "World"]


@dataclass(frozen=True)
class FormationDefaults:
    """A world's default formation for one follower (the ``[formation]`` table).

    Parameters
    ----------
    a_d : float
        Desired distance from the leader's centre to the follower's offset point, px, > 0.
    phi_d : float
        Desired bearing of that point, measured from the leader's heading, rad.
    b : float
        Distance of the follower's offset point ahead of its centre, px, >= 0.

    Examples
    --------
    >>> FormationDefaults().a_d
    60.0
    """

    a_d: float = 60.0
    phi_d: float = math.pi
    b: float = 10.0

    def __post_init__(self):
        if not (math.isfinite(self.a_d) and self.a_d > 0):
            raise ValueError(f"`a_d` must be finite and positive, got {self.a_d}")
        if not math.isfinite(self.phi_d):
            raise ValueError(f"`phi_d` must be finite, got {self.phi_d}")
        if not (math.isfinite(self.b) and self.b >= 0):
            raise ValueError(f"`b` must be finite and non-negative, got {self.b}")


@dataclass(frozen=True, eq=False)
class World:
    """A segment world: a rectangular area with walls, solid circles and solid polygons.

    Parameters
    ----------
    name : str
        Short name, e.g. ``"six-obstacles"``.
    description : str
        What the layout is and why (the design rationale).
    width, height : float
        The area ``[0, width] x [0, height]`` in px; its four sides are walls.
    px_per_cm : float
        Scale, for display only (Section 4 of [1]_: 1.8).
    start : (3,) array_like
        The leader's start pose ``(x, y, theta)`` in px, px, rad.
    target : (2,) array_like
        Target centre in px.
    target_radius : float
        A robot whose centre is within this distance of the target has reached it, px.
    walls : sequence of (K, 2) array_like
        Interior walls as polylines (zero thickness), K >= 2 points each.
    circles : (C, 3) array_like
        Solid circles ``(x, y, r)``.
    polygons : sequence of (K, 2) array_like
        Solid simple polygons, K >= 3 vertices, implicitly closed.
    formation : FormationDefaults
        The default follower placement.
    source : str
        Where the world came from (a file path or ``"<memory>"``), used in error messages.

    Notes
    -----
    No validation happens here beyond shapes; :func:`formation.world.files.parse_world`
    validates a file's content. Arrays are stored read-only.

    Examples
    --------
    >>> w = World(name="box", description="", width=100.0, height=80.0, px_per_cm=1.8,
    ...           start=[20.0, 40.0, 0.0], target=[80.0, 40.0], target_radius=5.0)
    >>> w.boundary_segments.shape
    (4, 2, 2)
    """

    name: str
    description: str
    width: float
    height: float
    px_per_cm: float
    start: np.ndarray
    target: np.ndarray
    target_radius: float
    walls: tuple = ()
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    polygons: tuple = ()
    formation: FormationDefaults = field(default_factory=FormationDefaults)
    source: str = "<memory>"

    def __post_init__(self):
        def frozen(x, shape_tail, what):
            a = np.array(x, dtype=float)
            if a.ndim != len(shape_tail) + 1 or a.shape[1:] != shape_tail:
                raise ValueError(f"`{what}` must have shape (K, {shape_tail}), got {a.shape}")
            a.setflags(write=False)
            return a

        start = np.array(self.start, dtype=float).reshape(-1)
        target = np.array(self.target, dtype=float).reshape(-1)
        if start.shape != (3,):
            raise ValueError(f"`start` must have 3 components, got shape {start.shape}")
        if target.shape != (2,):
            raise ValueError(f"`target` must have 2 components, got shape {target.shape}")
        start.setflags(write=False)
        target.setflags(write=False)
        circles = np.array(self.circles, dtype=float).reshape(-1, 3)
        circles.setflags(write=False)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "circles", circles)
        object.__setattr__(self, "walls", tuple(frozen(w, (2,), "walls") for w in self.walls))
        object.__setattr__(
            self, "polygons", tuple(frozen(p, (2,), "polygons") for p in self.polygons)
        )

    @property
    def size(self) -> tuple[float, float]:
        """The area's ``(width, height)`` in px."""
        return (float(self.width), float(self.height))

    @cached_property
    def boundary_segments(self) -> np.ndarray:
        """The four boundary walls as segments, shape (4, 2, 2)."""
        w, h = self.width, self.height
        c = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
        return np.stack([c, np.roll(c, -1, axis=0)], axis=1)

    @cached_property
    def interior_segments(self) -> np.ndarray:
        """Interior walls and polygon edges as segments ``(a, b)``, shape (S, 2, 2)."""
        parts = [np.stack([w[:-1], w[1:]], axis=1) for w in self.walls]
        parts += [np.stack([p, np.roll(p, -1, axis=0)], axis=1) for p in self.polygons]
        if not parts:
            return np.zeros((0, 2, 2))
        return np.concatenate(parts, axis=0)

    @cached_property
    def all_segments(self) -> np.ndarray:
        """Boundary walls, interior walls and polygon edges, shape (S + 4, 2, 2)."""
        return np.concatenate([self.boundary_segments, self.interior_segments], axis=0)

    def derived(self, key, compute):
        """Return ``compute(self)``, computed once per ``key`` for this world.

        A World is immutable (its arrays are read-only), so anything computed from it alone
        stays valid for its lifetime; the simulator keeps its per-world set-up here (the
        distance tables of :func:`formation.sim.simulate`), so that a world reused by many
        batches, as the jittered copies of a robustness grid are, is set up once. The values
        live on the instance (and travel with it when pickled), never in module state.

        Parameters
        ----------
        key : hashable
            Names the value, including every parameter of ``compute`` other than the world.
        compute : callable
            ``compute(world)``: must depend on the world's fields only.

        Returns
        -------
        object
            The value (the same object on every call with the same key).

        Examples
        --------
        >>> w = World(name="box", description="", width=100.0, height=80.0, px_per_cm=1.8,
        ...           start=[20.0, 40.0, 0.0], target=[80.0, 40.0], target_radius=5.0)
        >>> w.derived("area", lambda w: w.width * w.height)
        8000.0
        >>> w.derived("area", lambda w: 0.0)  # computed once: the first value stays
        8000.0
        """
        memo = self.__dict__.setdefault("_derived", {})
        if key not in memo:
            memo[key] = compute(self)
        return memo[key]
