"""The paper's worlds: segment worlds, occupancy grids, ray casting and swept collisions.

Section 4 of [1]_ describes a pixel-based simulator: a 500 x 450 px area bounded by walls, at
1.8 px per cm, with obstacles, range sensors of 300 px and disc robots of 35 px diameter. The
paper gives no coordinates. This module holds two representations of such a world:

- :class:`World`, the *segment world*: the rectangular area ``[0, width] x [0, height]`` (its
  boundary walls are implicit), interior walls as polylines, solid circles and solid polygons
  (rectangles and ellipses are stored as polygons). Loaded from the TOML files in
  ``data/environments/`` by :func:`load_world`.
- :class:`GridWorld`, an occupancy grid at pixel resolution, loaded from a PNG image
  (:func:`load_grid_png`) or rasterised from a segment world (:func:`rasterise`), ray-cast with
  the Amanatides-Woo traversal (:func:`grid_ray_cast`).

Frame: x to the right, y up, angles counter-clockwise from +x, lengths in pixels. Every
casting function is vectorised over arbitrary leading axes of rays.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".
.. [2] J. Amanatides and A. Woo, "A Fast Voxel Traversal Algorithm for Ray Tracing",
   Eurographics 1987, pp. 3-10.
"""

import math
import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from formation import constants, numerics
from formation._data import data_path
from formation.kinematics import wrap_angle

__all__ = [
    "FormationDefaults",
    "GridWorld",
    "World",
    "compare_casters",
    "disc_clearance",
    "environments_dir",
    "grid_ray_cast",
    "jitter_world",
    "load_grid_png",
    "load_world",
    "offset_point_start",
    "parse_world",
    "point_in_obstacle",
    "rasterise",
    "ray_cast",
    "save_grid_png",
    "swept_disc_toi",
    "world_names",
]

#: Segments per ellipse when an ellipse obstacle is turned into a polygon; with 32 sides the
#: polygon departs from an ellipse of semi-axis 80 px by at most 80 (1 - cos(pi/32)) = 0.39 px.
DEFAULT_ELLIPSE_SEGMENTS = 32


MAX_SIZE_PX = 5000.0

#: Cells of the grid on which :func:`parse_world` checks that the target can be reached.
_REACH_CELLS = 500_000

#: Tolerance, px^4, on ``sn (den - sn) >= 0``, the test that a ray meets a segment between its
#: ends (``s`` in [0, 1]): a ray through a shared polygon vertex must not slip between two edges
#: by round-off. For a segment of length L it admits ``s`` outside [0, 1] by about 1e-9 / L^2.
_Q_TOL = 1e-9

#: A ray whose direction crosses a segment's with ``|d x e|`` below this (px) counts as
#: parallel to it and misses it: a ray running exactly along a wall sees the wall's end only
#: through the segment that meets it there (for polygons, the next edge).
_PARALLEL_TOL = 1e-9

#: Extension of every segment at both ends in the float32 sensing kernel, px.
_FAST_EXTEND_PX = 1e-3

#: Far-away, never-hit padding used to stack worlds with different numbers of primitives.
_FAR = 1.0e7


# --------------------------------------------------------------------------------------------
# The segment world
# --------------------------------------------------------------------------------------------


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
    No validation happens here beyond shapes; :func:`parse_world` validates a file's content.
    Arrays are stored read-only.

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


def environments_dir() -> Path:
    """Return the folder holding the paper's environment files (``data/environments``).

    Returns
    -------
    pathlib.Path
        The folder; every ``*.toml`` file in it is a world available by name.

    Examples
    --------
    >>> environments_dir().name
    'environments'
    """
    return data_path("environments")


def world_names() -> list[str]:
    """List the names of the worlds in :func:`environments_dir`, sorted.

    Returns
    -------
    list of str
        File stems, e.g. ``"six-obstacles"``.

    Examples
    --------
    >>> "six-obstacles" in world_names()
    True
    """
    return sorted(p.stem for p in environments_dir().glob("*.toml"))


def load_world(name_or_path) -> World:
    """Load and validate a world from its name or from a TOML file.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A name from :func:`world_names` (``"open"``, ``"six-obstacles"``, ...) or a path to a
        ``.toml`` file of the same format.

    Returns
    -------
    World
        The validated world.

    Raises
    ------
    ValueError
        If the name is unknown, the file is not valid TOML, or a field is missing, of the wrong
        type, unknown or geometrically impossible; the message names the file and the field.

    Examples
    --------
    >>> w = load_world("open")
    >>> w.size, w.start.tolist()
    ((500.0, 450.0), [100.0, 300.0, 0.0])
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        candidate = environments_dir() / f"{name_or_path}.toml"
        if not candidate.exists():
            raise ValueError(
                f"`name_or_path` must be a .toml file or one of {world_names()}, "
                f"got {name_or_path!r}"
            )
        path = candidate
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text: {exc.reason} at byte {exc.start}") from exc
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the file: {exc.strerror or exc}") from exc
    return parse_world(data, source=str(path))


# --------------------------------------------------------------------------------------------
# TOML validation
# --------------------------------------------------------------------------------------------


class _Checker:
    """Small helpers that raise ValueError naming the source and the field."""

    def __init__(self, source):
        self.source = source

    def fail(self, fld, rule, value):
        raise ValueError(f"{self.source}: `{fld}` {rule}, got {value!r}")

    def table(self, data, fld, required, optional=()):
        if not isinstance(data, dict):
            self.fail(fld, "must be a table", data)
        allowed = set(required) | set(optional)
        for key in data:
            if key not in allowed:
                where = f"{fld}.{key}" if fld else key
                hint = _unit_hint(key, allowed)
                rule = f"is not a known field (known: {sorted(allowed)})"
                self.fail(where, hint or rule, data[key])
        for key in required:
            if key not in data:
                where = f"{fld}.{key}" if fld else key
                raise ValueError(f"{self.source}: `{where}` is missing")

    def number(self, value, fld, *, positive=False, nonnegative=False):
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(fld, "must be a number", value)
        value = float(value)
        if not math.isfinite(value):
            self.fail(fld, "must be finite", value)
        if positive and value <= 0:
            self.fail(fld, "must be positive", value)
        if nonnegative and value < 0:
            self.fail(fld, "must be non-negative", value)
        return value

    def string(self, value, fld):
        if not isinstance(value, str):
            self.fail(fld, "must be a string", value)
        return value

    def point(self, value, fld):
        if not isinstance(value, list) or len(value) != 2:
            self.fail(fld, "must be a list of 2 numbers [x, y]", value)
        return [self.number(v, f"{fld}[{i}]") for i, v in enumerate(value)]

    def points(self, value, fld, min_count):
        if not isinstance(value, list) or len(value) < min_count:
            self.fail(fld, f"must be a list of at least {min_count} points [x, y]", value)
        return np.array([self.point(p, f"{fld}[{i}]") for i, p in enumerate(value)])

    def array_of_tables(self, data, key):
        items = data.get(key, [])
        if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
            self.fail(key, "must be an array of tables ([[...]])", items)
        return items


#: Unit suffixes of environment-file fields; a field given in another unit is named as such.
_UNIT_SUFFIXES = ("_px", "_deg", "_rad", "_cm", "_mm", "_m", "_in")


def _unit_hint(key, allowed):
    """A message for a field written in the wrong unit (``heading_rad`` for ``heading_deg``)."""
    for suffix in _UNIT_SUFFIXES:
        if key.endswith(suffix):
            stem = key[: -len(suffix)]
            for known in sorted(allowed):
                if known != key and (known == stem or known.startswith(stem + "_")):
                    return f"is in the wrong unit ({suffix[1:]}): write `{known}`"
    return None


def _rectangle_polygon(center, size, angle):
    w, h = size
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2.0
    c, s = numerics.cos_(angle), numerics.sin_(angle)
    return numerics.matmul(corners, np.array([[c, s], [-s, c]])) + np.asarray(center)


def _ellipse_polygon(center, semi_axes, angle, n):
    # Vertices on the ellipse; the polygon is inscribed (its edges lie inside the ellipse).
    u = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    pts = np.stack([semi_axes[0] * numerics.cos(u), semi_axes[1] * numerics.sin(u)], axis=-1)
    c, s = numerics.cos_(angle), numerics.sin_(angle)
    return numerics.matmul(pts, np.array([[c, s], [-s, c]])) + np.asarray(center)


def parse_world(data: dict, *, source: str = "<memory>", require_reachable: bool = True) -> World:
    """Build and validate a :class:`World` from the content of an environment file.

    Parameters
    ----------
    data : dict
        The parsed TOML document (see ``data/environments/*.toml`` for the format: ``name``,
        ``description``, ``size_px``, ``px_per_cm``, tables ``start``, ``target`` and
        optionally ``formation``, arrays of tables ``walls``, ``circles``, ``rectangles``,
        ``polygons``, ``ellipses``).
    source : str
        The file name to quote in error messages.
    require_reachable : bool
        Refuse a target that a robot cannot reach from the start (see Notes); True by
        default. Pass False for a world meant for geometry only (a closed wall, say).

    Returns
    -------
    World
        The validated world; rectangles and ellipses become polygons.

    Raises
    ------
    ValueError
        On an unknown key (a field in the wrong unit, e.g. ``heading_rad``, is named as
        such), a missing field, a wrong type, a non-positive size or radius, a side longer
        than ``MAX_SIZE_PX`` (5000 px), a point outside the area, a start pose (leader or
        derived follower) whose disc overlaps geometry, or a target outside the area, inside
        an obstacle, so close to one that a robot cannot sit on it, or unreachable from the
        start (see Notes). The message starts with ``source`` and names the field.

    Notes
    -----
    *Reachability.* The target is refused when no disc of the robot's radius ``R`` can move
    from the start to it. The walls' and obstacles' outlines are marked on a grid of cells of
    side ``h`` (1 px; more for areas above 500,000 px^2), with the boundary as a frame of
    occupied cells; a cell is free when its centre lies at least ``R - 1.5 h`` from every
    marked cell's centre (a Euclidean distance transform), and a flood fill (8-connected)
    from the start's cell must reach the target's. A marked cell's centre lies within
    ``h / sqrt(2)`` of the geometry, so along a free path of the disc the nearest cell
    centres are at least ``R - sqrt(2) h`` from every marked cell, are free, and form an
    8-connected chain: a reachable target is never refused. A passage narrower than ``2 R``
    by up to ``3 h`` may let the check pass where the robot cannot go: the check is
    necessary, not sufficient.

    Examples
    --------
    >>> doc = {"name": "box", "description": "empty", "size_px": [200, 150], "px_per_cm": 1.8,
    ...        "start": {"x": 100, "y": 75, "heading_deg": 0},
    ...        "target": {"x": 170, "y": 75, "radius": 10}}
    >>> parse_world(doc).target.tolist()
    [170.0, 75.0]
    >>> parse_world({**doc, "colour": "red"})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: <memory>: `colour` is not a known field (known: [...]), got 'red'
    """
    ck = _Checker(source)
    ck.table(
        data,
        "",
        required=("name", "description", "size_px", "px_per_cm", "start", "target"),
        optional=("formation", "walls", "circles", "rectangles", "polygons", "ellipses"),
    )
    name = ck.string(data["name"], "name")
    description = ck.string(data["description"], "description")
    size = data["size_px"]
    if not isinstance(size, list) or len(size) != 2:
        ck.fail("size_px", "must be a list [width, height]", size)
    width = ck.number(size[0], "size_px[0]", positive=True)
    height = ck.number(size[1], "size_px[1]", positive=True)
    for k, side in enumerate((width, height)):
        if side > MAX_SIZE_PX:
            ck.fail(f"size_px[{k}]", f"must be at most {MAX_SIZE_PX} px", side)
    px_per_cm = ck.number(data["px_per_cm"], "px_per_cm", positive=True)

    def inside_area(xy, fld):
        x, y = xy
        if not (0.0 <= x <= width and 0.0 <= y <= height):
            ck.fail(fld, f"must lie inside the area [0, {width:g}] x [0, {height:g}]", [x, y])

    st = data["start"]
    ck.table(st, "start", required=("x", "y", "heading_deg"))
    start = [
        ck.number(st["x"], "start.x"),
        ck.number(st["y"], "start.y"),
        math.radians(ck.number(st["heading_deg"], "start.heading_deg")),
    ]
    inside_area(start[:2], "start")
    tg = data["target"]
    ck.table(tg, "target", required=("x", "y", "radius"))
    target = [ck.number(tg["x"], "target.x"), ck.number(tg["y"], "target.y")]
    target_radius = ck.number(tg["radius"], "target.radius", positive=True)
    inside_area(target, "target")

    fm = data.get("formation", {})
    ck.table(fm, "formation", required=(), optional=("a_d", "phi_d_deg", "b"))
    defaults = FormationDefaults()
    formation = FormationDefaults(
        a_d=ck.number(fm.get("a_d", defaults.a_d), "formation.a_d", positive=True),
        phi_d=math.radians(
            ck.number(fm.get("phi_d_deg", math.degrees(defaults.phi_d)), "formation.phi_d_deg")
        ),
        b=ck.number(fm.get("b", defaults.b), "formation.b", nonnegative=True),
    )

    walls = []
    for i, item in enumerate(ck.array_of_tables(data, "walls")):
        ck.table(item, f"walls[{i}]", required=("points",))
        pts = ck.points(item["points"], f"walls[{i}].points", 2)
        for j, p in enumerate(pts):
            inside_area(p, f"walls[{i}].points[{j}]")
        walls.append(pts)
    circles = []
    for i, item in enumerate(ck.array_of_tables(data, "circles")):
        ck.table(item, f"circles[{i}]", required=("center", "radius"))
        c = ck.point(item["center"], f"circles[{i}].center")
        inside_area(c, f"circles[{i}].center")
        circles.append([*c, ck.number(item["radius"], f"circles[{i}].radius", positive=True)])
    polygons = []
    for i, item in enumerate(ck.array_of_tables(data, "rectangles")):
        fld = f"rectangles[{i}]"
        ck.table(item, fld, required=("center", "size"), optional=("angle_deg",))
        c = ck.point(item["center"], f"{fld}.center")
        sz = item["size"]
        if not isinstance(sz, list) or len(sz) != 2:
            ck.fail(f"{fld}.size", "must be a list [width, height]", sz)
        sz = [ck.number(v, f"{fld}.size[{k}]", positive=True) for k, v in enumerate(sz)]
        angle = math.radians(ck.number(item.get("angle_deg", 0.0), f"{fld}.angle_deg"))
        inside_area(c, f"{fld}.center")
        polygons.append(_rectangle_polygon(c, sz, angle))
    for i, item in enumerate(ck.array_of_tables(data, "polygons")):
        ck.table(item, f"polygons[{i}]", required=("points",))
        pts = ck.points(item["points"], f"polygons[{i}].points", 3)
        for j, p in enumerate(pts):
            inside_area(p, f"polygons[{i}].points[{j}]")
        polygons.append(pts)
    for i, item in enumerate(ck.array_of_tables(data, "ellipses")):
        fld = f"ellipses[{i}]"
        ck.table(item, fld, required=("center", "semi_axes"), optional=("angle_deg", "segments"))
        c = ck.point(item["center"], f"{fld}.center")
        ax = item["semi_axes"]
        if not isinstance(ax, list) or len(ax) != 2:
            ck.fail(f"{fld}.semi_axes", "must be a list [a, b]", ax)
        ax = [ck.number(v, f"{fld}.semi_axes[{k}]", positive=True) for k, v in enumerate(ax)]
        angle = math.radians(ck.number(item.get("angle_deg", 0.0), f"{fld}.angle_deg"))
        n = item.get("segments", DEFAULT_ELLIPSE_SEGMENTS)
        if isinstance(n, bool) or not isinstance(n, int) or not 8 <= n <= 4096:
            ck.fail(f"{fld}.segments", "must be an integer in [8, 4096]", n)
        inside_area(c, f"{fld}.center")
        polygons.append(_ellipse_polygon(c, ax, angle, n))

    world = World(
        name=name,
        description=description,
        width=width,
        height=height,
        px_per_cm=px_per_cm,
        start=start,
        target=target,
        target_radius=target_radius,
        walls=tuple(walls),
        circles=np.array(circles).reshape(-1, 3),
        polygons=tuple(polygons),
        formation=formation,
        source=source,
    )
    _check_placements(world, ck)
    if require_reachable:
        _check_reachable(world, ck)
    return world


def _check_reachable(world: World, ck: _Checker) -> None:
    """Refuse a target that no robot-sized disc could reach from the start (see parse_world)."""
    from scipy import ndimage

    r = constants.ROBOT_RADIUS_PX
    res = max(1.0, math.sqrt(world.width * world.height / _REACH_CELLS))
    nx, ny = math.ceil(world.width / res), math.ceil(world.height / res)
    occ = np.zeros((ny + 2, nx + 2), dtype=bool)  # a frame of occupied cells: the boundary
    occ[[0, -1]] = True
    occ[:, [0, -1]] = True
    _supercover(occ[1:-1, 1:-1], res, world.interior_segments)
    for x, y, cr in world.circles:  # outlines sampled every res / 4 at most
        u = np.linspace(0.0, 2.0 * np.pi, max(16, math.ceil(8 * np.pi * cr / res)))
        i = np.floor((x + cr * numerics.cos(u)) / res).astype(int) + 1
        j = np.floor((y + cr * numerics.sin(u)) / res).astype(int) + 1
        occ[np.clip(j, 0, ny + 1), np.clip(i, 0, nx + 1)] = True
    gap = ndimage.distance_transform_edt(~occ) * res  # cell centre to an outline's cell
    labels, _ = ndimage.label(gap >= r - 1.5 * res, structure=np.ones((3, 3)))

    def label(xy):
        return labels[min(int(xy[1] / res), ny - 1) + 1, min(int(xy[0] / res), nx - 1) + 1]

    if label(world.start) != label(world.target):
        ck.fail(
            "target",
            f"cannot be reached from the start: the free space of a disc of radius {r} px "
            "does not connect them",
            world.target.tolist(),
        )


def _check_placements(world: World, ck: _Checker) -> None:
    r = constants.ROBOT_RADIUS_PX
    follower = offset_point_start(
        world.start, a=world.formation.a_d, phi=world.formation.phi_d, b=world.formation.b
    )
    for fld, pose in (("start", world.start), ("formation", follower)):
        gap = float(disc_clearance(world, pose[:2], radius=r))
        if gap < 0:
            who = "the leader's" if fld == "start" else "the follower's derived"
            ck.fail(
                fld,
                f"puts {who} start disc (radius {r} px) {-gap:.3g} px into geometry",
                [round(float(v), 3) for v in pose],
            )
    if point_in_obstacle(world, world.target):
        ck.fail("target", "lies inside an obstacle", world.target.tolist())
    if disc_clearance(world, world.target, radius=r) < 0:
        ck.fail(
            "target",
            f"is closer than the robot radius ({r} px) to geometry: no robot can stand on it",
            world.target.tolist(),
        )


def offset_point_start(leader_pose, *, a, phi, b):
    """Place a follower so that its offset point sits at ``(a, phi)`` from its leader.

    Parameters
    ----------
    leader_pose : (..., 3) array_like
        The leader's pose ``(x, y, theta_m)`` in px, px, rad.
    a : array_like
        Distance from the leader's centre to the follower's offset point, px.
    phi : array_like
        Bearing of that point from the leader's heading, rad.
    b : array_like
        How far the offset point lies ahead of the follower's centre, px.

    Returns
    -------
    ndarray, shape (..., 3)
        The follower's pose, with its heading equal to the leader's.

    Notes
    -----
    With the follower's heading :math:`\\theta_n = \\theta_m`, the offset point
    :math:`(x_n + b\\cos\\theta_n, y_n + b\\sin\\theta_n)` equals
    :math:`(x_m + a\\cos(\\phi + \\theta_m), y_m + a\\sin(\\phi + \\theta_m))`, the
    separation-bearing geometry of Eqs. 5-8 of [1]_ with the follower's offset along its own
    heading. Solving for the centre gives the formula computed here.

    Examples
    --------
    >>> offset_point_start([100.0, 300.0, 0.0], a=60.0, phi=np.pi, b=10.0).round(9)
    array([ 30., 300.,   0.])
    """
    pose = np.asarray(leader_pose, dtype=float)
    a, phi, b = (np.asarray(v, dtype=float) for v in (a, phi, b))
    x, y, th = pose[..., 0], pose[..., 1], pose[..., 2]
    th = np.broadcast_to(th, np.broadcast_shapes(th.shape, a.shape, phi.shape, b.shape))
    return np.stack(
        [
            x + a * numerics.cos(phi + th) - b * numerics.cos(th),
            y + a * numerics.sin(phi + th) - b * numerics.sin(th),
            th,
        ],
        axis=-1,
    )


def jitter_world(world: World, rng: np.random.Generator, *, obstacle_px=10.0, start_px=0.0,
                 heading_rad=0.0, tries=100):  # fmt: skip
    """Return a copy of a world with its obstacles (and optionally its start) moved at random.

    Parameters
    ----------
    world : World
        The world to perturb.
    rng : numpy.random.Generator
        The only source of randomness.
    obstacle_px : float
        Each circle and polygon moves by a vector uniform in ``[-obstacle_px, obstacle_px]^2``.
        Walls and the target stay.
    start_px : float
        The leader's start moves by a vector uniform in ``[-start_px, start_px]^2`` (the
        follower's start follows, from the ``[formation]`` table).
    heading_rad : float
        The start heading turns by an angle uniform in ``[-heading_rad, heading_rad]``.
    tries : int
        Draws to attempt before giving up; a draw is kept only if the world still validates.

    Returns
    -------
    World
        The perturbed world, named ``"<name>~jitter"``.

    Raises
    ------
    ValueError
        If a jitter size is negative or no valid draw was found in ``tries`` attempts.

    Examples
    --------
    >>> w = jitter_world(load_world("four-obstacles"), np.random.default_rng(0))
    >>> w.name
    'four-obstacles~jitter'
    """
    for name, value in (("obstacle_px", obstacle_px), ("start_px", start_px),
                        ("heading_rad", heading_rad)):  # fmt: skip
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"`{name}` must be finite and non-negative, got {value}")
    ck = _Checker(f"{world.source} (jittered)")
    for _ in range(int(tries)):
        shifts = rng.uniform(-obstacle_px, obstacle_px, size=(len(world.circles), 2))
        circles = world.circles.copy()
        circles[:, :2] += shifts
        polygons = tuple(
            p + rng.uniform(-obstacle_px, obstacle_px, size=2) for p in world.polygons
        )
        start = world.start + np.concatenate(
            [rng.uniform(-start_px, start_px, size=2), rng.uniform(-heading_rad, heading_rad, 1)]
        )
        start[2] = wrap_angle(start[2])
        candidate = replace(world, name=f"{world.name}~jitter", circles=circles,
                            polygons=polygons, start=start)  # fmt: skip
        if not (0 <= start[0] <= world.width and 0 <= start[1] <= world.height):
            continue
        try:
            _check_placements(candidate, ck)
        except ValueError:
            continue
        return candidate
    raise ValueError(f"`tries`: no valid jitter of {world.name!r} found in {tries} draws")


# --------------------------------------------------------------------------------------------
# Exact geometry queries (float64)
# --------------------------------------------------------------------------------------------


def _check_finite(name, arr):
    """Return ``arr``; ValueError naming ``name`` and a bad value when an entry is not finite."""
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(f"`{name}` must be finite, got {arr[bad].flat[0]} in it")
    return arr


def _points_in_polygon(xy, poly):
    # Even-odd rule, vectorised over points (..., 2).
    x, y = xy[..., 0, None], xy[..., 1, None]
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.count_nonzero(crosses & (x < x_at), axis=-1) % 2 == 1


def point_in_obstacle(world: World, xy):
    """Tell whether points lie inside a solid obstacle (a circle or a polygon).

    Parameters
    ----------
    world : World
        The world.
    xy : (..., 2) array_like
        Points in px.

    Returns
    -------
    ndarray of bool, shape (...)
        True inside a circle (strictly) or a polygon (even-odd rule). Walls have no inside.

    Examples
    --------
    >>> w = load_world("six-obstacles")
    >>> bool(point_in_obstacle(w, w.start[:2]))
    False
    """
    xy = np.asarray(xy, dtype=float)
    inside = np.zeros(xy.shape[:-1], dtype=bool)
    if len(world.circles):
        rel = xy[..., None, :] - world.circles[:, :2]
        d2 = (rel * rel).sum(-1)
        inside |= (d2 < world.circles[:, 2] * world.circles[:, 2]).any(-1)
    for poly in world.polygons:
        inside |= _points_in_polygon(xy, poly)
    return inside


def _point_segment_distance(xy, seg):
    # xy (..., 2), seg (S, 2, 2) -> (..., S)
    a, e = seg[:, 0], seg[:, 1] - seg[:, 0]
    rel = xy[..., None, :] - a
    ee = (e * e).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ee > 0, (rel * e).sum(-1) / ee, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return numerics.hypot(*np.moveaxis(rel - s[..., None] * e, -1, 0))


def disc_clearance(world: World, xy, *, radius=constants.ROBOT_RADIUS_PX):
    """Return the gap between discs and the world's geometry (negative when overlapping).

    Parameters
    ----------
    world : World
        The world.
    xy : (..., 2) array_like
        Disc centres in px.
    radius : float
        Disc radius in px (the paper's robot: 17.5).

    Returns
    -------
    ndarray, shape (...)
        ``distance(centre, geometry) - radius``, where geometry is every wall (boundary and
        interior), circle and polygon; for a centre inside a solid obstacle the distance counts
        as negative, so the result is below ``-radius``.

    Examples
    --------
    >>> w = load_world("open")
    >>> float(disc_clearance(w, [100.0, 300.0], radius=17.5))
    82.5
    """
    xy = _check_finite("xy", np.asarray(xy, dtype=float))
    d = _point_segment_distance(xy, world.all_segments).min(-1)
    if len(world.circles):
        dc = numerics.hypot(*np.moveaxis(xy[..., None, :] - world.circles[:, :2], -1, 0))
        d = np.minimum(d, (np.abs(dc - world.circles[:, 2])).min(-1))
    outside_area = (xy[..., 0] < 0) | (xy[..., 0] > world.width)
    outside_area |= (xy[..., 1] < 0) | (xy[..., 1] > world.height)
    d = np.where(point_in_obstacle(world, xy) | outside_area, -d, d)
    return d - radius


# --------------------------------------------------------------------------------------------
# Ray casting against a segment world
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _KernelGeometry:
    """Geometry arrays for :func:`formation._sense_kernel.sense` (``W`` worlds: 1 or R).

    ``ox, oy`` (W,) the area's centre; ``box`` (4, W) float64 ``xmin, xmax, ymin, ymax``;
    ``seg`` (5, S, W) float32 ``ax, ay, ex, ey, cross(a, e)`` and ``circ`` (3, C, W) float32
    ``cx, cy, r``, both relative to the centre (as :attr:`_Geometry.fast`).
    """

    ox: np.ndarray
    oy: np.ndarray
    box: np.ndarray
    seg: np.ndarray
    circ: np.ndarray

    @property
    def kernel(self):
        """Itself: what :func:`formation.sensors._ranges` reads of a geometry."""
        return self

    def take(self, runs):
        """Select runs (only when there is one world per run): the same arrays as taking the
        :class:`_Geometry` first, bit for bit (every term is computed column by column)."""
        if self.box.shape[1] == 1:
            return self
        c = np.ascontiguousarray
        return _KernelGeometry(ox=c(self.ox[runs]), oy=c(self.oy[runs]),
                               box=c(self.box[:, runs]), seg=c(self.seg[:, :, runs]),
                               circ=c(self.circ[:, :, runs]))  # fmt: skip


@dataclass(frozen=True, eq=False)
class _Geometry:
    """Primitive arrays of one or several stacked worlds, laid out for the casting kernels.

    Segment terms have shape (S, 1, Rw), circles (C, 1, Rw), the box (1, Rw): ``Rw`` is 1 (one
    world shared by every ray) or the number of runs (one world per run, padded with far-away
    primitives that no ray of range < 1e6 px can reach). Rays come as (m, R) arrays, runs last,
    so every kernel works on (primitives, m, R) with long contiguous inner loops.
    """

    ax: np.ndarray
    ay: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    axe: np.ndarray  # cross(a, e)
    cx: np.ndarray
    cy: np.ndarray
    cr: np.ndarray
    xmin: np.ndarray
    xmax: np.ndarray
    ymin: np.ndarray
    ymax: np.ndarray

    @cached_property
    def fast(self):
        """float32 segment and circle terms for the sensing kernel (:func:`_cast`, ``fast``).

        Coordinates are taken relative to the area's centre (halving their magnitude), and
        every segment is extended by ``_FAST_EXTEND_PX`` at both ends so that a ray through a
        vertex shared by two edges cannot slip between them by float32 round-off.
        """
        ox = 0.5 * (self.xmin + self.xmax)[None]
        oy = 0.5 * (self.ymin + self.ymax)[None]
        length = numerics.hypot(self.ex, self.ey)
        grow = np.where(length > 0, _FAST_EXTEND_PX / np.maximum(length, 1e-300), 0.0)
        ax, ay = self.ax - ox - grow * self.ex, self.ay - oy - grow * self.ey
        ex, ey = self.ex * (1 + 2 * grow), self.ey * (1 + 2 * grow)
        f = np.float32
        return (ox, oy, ax.astype(f), ay.astype(f), ex.astype(f), ey.astype(f),
                (ax * ey - ay * ex).astype(f), (self.cx - ox).astype(f),
                (self.cy - oy).astype(f), self.cr.astype(f))  # fmt: skip

    @cached_property
    def kernel(self):
        """:attr:`fast`'s arrays packed for the compiled sensing kernel
        (:func:`formation._sense_kernel.sense`): contiguous, worlds last."""
        ox, oy, ax, ay, ex, ey, axe, cx, cy, cr = self.fast
        flat = lambda a: a.reshape(a.shape[0], a.shape[-1])  # noqa: E731  (P, 1, Rw) -> (P, Rw)
        return _KernelGeometry(
            ox=np.ascontiguousarray(ox.reshape(-1)),
            oy=np.ascontiguousarray(oy.reshape(-1)),
            box=np.concatenate([self.xmin, self.xmax, self.ymin, self.ymax]),
            seg=np.ascontiguousarray(np.stack([flat(a) for a in (ax, ay, ex, ey, axe)])),
            circ=np.ascontiguousarray(np.stack([flat(a) for a in (cx, cy, cr)])),
        )

    @cached_property
    def planar(self):
        """The terms as contiguous arrays for :func:`formation._sense_kernel.distance`: the
        box ``xmin, xmax, ymin, ymax`` (W,), then ``ax, ay, ex, ey, cx, cy, cr`` (P, W)."""
        box = (np.ascontiguousarray(b.reshape(-1)) for b in (self.xmin, self.xmax, self.ymin,
                                                              self.ymax))  # fmt: skip
        terms = (self.ax, self.ay, self.ex, self.ey, self.cx, self.cy, self.cr)
        return (*box, *(np.ascontiguousarray(a.reshape(a.shape[0], a.shape[-1])) for a in terms))

    def lift(self, ndim):
        """The same geometry with primitive arrays shaped (P, 1, ..., 1, Rw), ndim + 1 axes."""
        cache = self.__dict__.setdefault("_lifted", {})
        if ndim not in cache:
            cache[ndim] = self._lift(ndim)
        return cache[ndim]

    def _lift(self, ndim):
        up = lambda a: a.reshape(a.shape[0], *([1] * (ndim - 1)), a.shape[-1])  # noqa: E731
        lifted = _Geometry(
            *(up(a) for a in (self.ax, self.ay, self.ex, self.ey, self.axe)),
            *(up(a) for a in (self.cx, self.cy, self.cr)),
            self.xmin, self.xmax, self.ymin, self.ymax,
        )  # fmt: skip
        ox, oy, *rest = self.fast
        lifted.__dict__["fast"] = (up(ox), up(oy), *(up(a) for a in rest))
        return lifted

    def take(self, runs):
        """Select runs (only when there is one world per run)."""
        if self.xmin.shape[1] == 1:
            return self
        return _Geometry(
            *(a[:, :, runs] for a in (self.ax, self.ay, self.ex, self.ey, self.axe)),
            *(a[:, :, runs] for a in (self.cx, self.cy, self.cr)),
            *(a[:, runs] for a in (self.xmin, self.xmax, self.ymin, self.ymax)),
        )


def _primitives(world: World, inflate: float):
    """Segments (S, 2, 2) and circles (C, 3) of the interior geometry grown by ``inflate``."""
    seg = world.interior_segments
    circles = world.circles.copy()
    circles[:, 2] += inflate
    if inflate > 0 and len(seg):
        # Minkowski sum of each segment with a disc: two offset copies and two end caps.
        e = seg[:, 1] - seg[:, 0]
        n = np.stack([-e[:, 1], e[:, 0]], axis=-1) / numerics.hypot(e[:, 0], e[:, 1])[:, None]
        n = n[:, None, :] * inflate
        seg = np.concatenate([seg + n, seg - n], axis=0)
        ends = np.unique(world.interior_segments.reshape(-1, 2), axis=0)
        caps = np.column_stack([ends, np.full(len(ends), inflate)])
        circles = np.concatenate([circles, caps], axis=0)
    return seg, circles


def _compile(worlds, *, inflate: float = 0.0) -> _Geometry:
    """Stack one or several worlds into kernel arrays; ``inflate`` grows every obstacle."""
    worlds = list(worlds)
    prims = [_primitives(w, inflate) for w in worlds]
    n_seg = max(len(s) for s, _ in prims)
    n_cir = max(len(c) for _, c in prims)
    rw = len(worlds)
    seg = np.zeros((n_seg, rw, 2, 2))
    seg[:, :, 0] = -_FAR
    seg[:, :, 1] = -_FAR
    seg[:, :, 1, 0] += 1.0
    cir = np.zeros((n_cir, rw, 3))
    cir[:, :, :2] = -_FAR
    cir[:, :, 2] = 1.0
    for r, (s, c) in enumerate(prims):
        seg[: len(s), r] = s
        cir[: len(c), r] = c
    a, e = seg[:, :, 0], seg[:, :, 1] - seg[:, :, 0]
    col = lambda v: np.ascontiguousarray(v)[:, None, :]  # noqa: E731
    box = np.array([[inflate, w.width - inflate, inflate, w.height - inflate] for w in worlds])
    return _Geometry(
        ax=col(a[..., 0]),
        ay=col(a[..., 1]),
        ex=col(e[..., 0]),
        ey=col(e[..., 1]),
        axe=col(a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]),
        cx=col(cir[..., 0]),
        cy=col(cir[..., 1]),
        cr=col(cir[..., 2]),
        xmin=box[None, :, 0],
        xmax=box[None, :, 1],
        ymin=box[None, :, 2],
        ymax=box[None, :, 3],
    )


def _cast_box(g: _Geometry, px, py, dx, dy):
    # Exit distance from the box [xmin, xmax] x [ymin, ymax] for rays starting inside it.
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.fmax((g.xmin - px) / dx, (g.xmax - px) / dx)
        ty = np.fmax((g.ymin - py) / dy, (g.ymax - py) / dy)
    return np.maximum(np.fmin(tx, ty), 0.0)


def _cast_circles(g: _Geometry, px, py, dx, dy, circles=None):
    # Nearest root t = b - sqrt(b^2 - |c - p|^2 + r^2) with b = d . (c - p); NaN (a miss)
    # or a negative root (behind, or the origin inside) counts as no hit.
    cx, cy, cr = (g.cx, g.cy, g.cr) if circles is None else circles
    if cx.shape[0] == 0:
        return np.full(np.broadcast_shapes(px.shape, dx.shape), np.inf)
    rx, ry = cx - px, cy - py
    b = rx * dx
    b += ry * dy
    cc = rx * rx
    cc += ry * ry
    cc -= cr * cr
    with np.errstate(invalid="ignore"):
        disc = b * b
        disc -= cc
        np.sqrt(disc, out=disc)
        t = np.subtract(b, disc, out=b)
    t[~(t >= 0)] = np.inf
    return t.min(axis=0)


def _segment_hits(ax, ay, ex, ey, axe, px, py, dx, dy):
    """Distances (S, ...) from rays to segments, inf where a ray misses.

    For a ray ``p + t d`` and a segment ``a + s e``: ``den = d x e``,
    ``t = ((a - p) x e) / den`` and ``s = ((a - p) x d) / den``; a hit needs ``0 <= s <= 1``,
    tested without division as ``q = sn (den - sn) >= 0`` on the numerator ``sn``, and
    ``t >= 0``: both at once as ``min(q, t) >= 0``, which NaN fails. In float64 a (nearly)
    parallel pair, ``|den| <= _PARALLEL_TOL``, is a miss; the float32 sensing pass skips that
    test (exactly collinear rays are of measure zero).
    ``px, py`` may have a length-1 axis where ``dx, dy`` do not (rays sharing an origin): the
    origin-only numerator is then computed once per origin.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tn = px * ey
        tn -= py * ex
        np.subtract(axe, tn, out=tn)  # (a - p) x e, per origin
        den = dx * ey
        den -= dy * ex
        sn = dy * ax
        sn -= dx * ay
        sn -= px * dy - py * dx  # (a - p) x d
        t = np.divide(tn, den)
        exact = den.dtype == np.float64
        if exact:  # a ray (nearly) parallel to a segment misses it: no 0/0 junk
            ok = np.abs(den) > _PARALLEL_TOL
        np.subtract(den, sn, out=den)
        den *= sn  # >= 0 exactly when s in [0, 1]
        if exact:
            den += _Q_TOL
            den[~ok] = -1.0
        np.minimum(den, t, out=den)  # q >= 0 and t >= 0 at once; NaN fails below
    t[~(den >= 0.0)] = np.inf
    return t


def _cast(g: _Geometry, px, py, dx, dy, *, fast=False):
    """First-hit distance of rays ``p + t d``.

    Ray arrays have the runs last, (..., R), broadcast against the world's ``Rw``; origins may
    keep length-1 axes where several rays share them. Everything is float64 and exact except,
    with ``fast``, segments and circles, done in float32 (coordinates relative to the area's
    centre, segments extended by ``_FAST_EXTEND_PX``): their distances differ from the exact
    ones by about 1e-4 px (float32 round-off on coordinates of a few hundred px), more only
    for rays grazing a segment or a circle, and a ray passing within 1e-3 px of a wall's free
    end counts as a hit. The area's boundary stays float64.
    """
    ndim = max(np.ndim(px), np.ndim(dx))
    if ndim != 2:  # give the primitive arrays (P, 1, ..., 1, Rw) to match the rays
        g = g.lift(ndim)
    t = _cast_box(g, px, py, dx, dy)
    if fast:
        ox, oy, ax, ay, ex, ey, axe, cx, cy, cr = g.fast
        f = np.float32
        px, py = (px - ox[0]).astype(f), (py - oy[0]).astype(f)
        dx, dy = dx.astype(f), dy.astype(f)
        t = np.minimum(t, _cast_circles(g, px, py, dx, dy, circles=(cx, cy, cr)))
        if ax.shape[0]:
            t = np.minimum(t, _segment_hits(ax, ay, ex, ey, axe, px, py, dx, dy).min(axis=0))
        return t
    t = np.minimum(t, _cast_circles(g, px, py, dx, dy))
    if g.ax.shape[0]:
        t = np.minimum(t, _segment_hits(g.ax, g.ay, g.ex, g.ey, g.axe, px, py, dx, dy).min(0))
    return t


def ray_cast(world: World, origins, angles, *, max_range=np.inf, radius=0.0):
    """Cast rays in a segment world and return the distance to the first hit.

    Parameters
    ----------
    world : World
        The world; rays see its boundary walls, interior walls, circles and polygons.
    origins : (..., 2) array_like
        Ray origins in px, inside the area and outside every obstacle (grown by ``radius``).
    angles : (...) array_like
        Ray directions in rad, counter-clockwise from +x; broadcast against ``origins[..., 0]``.
    max_range : float
        Longest distance returned, px; a ray that hits nothing nearer returns ``max_range``.
    radius : float
        Grow every obstacle by this many px (shrink the area likewise): the result is then
        the distance a disc of that radius can travel along the ray before touching anything.

    Returns
    -------
    ndarray
        Distances in px, shape ``broadcast(origins[..., 0], angles)``, in ``[0, max_range]``.

    Raises
    ------
    ValueError
        If ``origins`` has no last axis of length 2, or ``max_range`` or ``radius`` is
        negative or NaN.

    Notes
    -----
    A ray :math:`p + t d` meets a segment :math:`a + s e` at
    :math:`t = (a - p) \\times e / (d \\times e)`,
    :math:`s = (a - p) \\times d / (d \\times e)`, a hit when :math:`0 \\le s \\le 1` and
    :math:`t \\ge 0`; a circle of centre :math:`c` and radius :math:`r` at
    :math:`t = \\beta - \\sqrt{\\beta^2 - |c - p|^2 + r^2}` with :math:`\\beta = d\\cdot(c-p)`;
    the area's boundary at the exit of its box. Grown by ``radius``, a segment becomes a
    capsule (two offset segments and two end circles), a circle's radius grows and the box
    shrinks. Everything is float64 and elementwise, so a ray's result does not depend on the
    other rays cast with it.

    Examples
    --------
    >>> w = load_world("open")
    >>> ray_cast(w, [[100.0, 300.0], [100.0, 300.0]], [0.0, np.pi / 2]).tolist()
    [400.0, 150.0]
    >>> float(ray_cast(w, [100.0, 300.0], 0.0, max_range=300.0))
    300.0
    """
    origins = np.asarray(origins, dtype=float)
    if origins.ndim == 0 or origins.shape[-1] != 2:
        raise ValueError(f"`origins` must have shape (..., 2), got shape {origins.shape}")
    if not max_range >= 0:
        raise ValueError(f"`max_range` must be non-negative, got {max_range}")
    if not (radius >= 0 and math.isfinite(radius)):
        raise ValueError(f"`radius` must be finite and non-negative, got {radius}")
    angles = np.asarray(angles, dtype=float)
    _check_finite("origins", origins)
    _check_finite("angles", angles)
    shape = np.broadcast_shapes(origins.shape[:-1], angles.shape)
    px = np.broadcast_to(origins[..., 0], shape).reshape(-1, 1)
    py = np.broadcast_to(origins[..., 1], shape).reshape(-1, 1)
    ang = np.broadcast_to(angles, shape).reshape(-1, 1)
    t = _cast(_compile([world], inflate=radius), px, py, numerics.cos(ang), numerics.sin(ang))
    return np.minimum(t, max_range).reshape(shape)


def swept_disc_toi(world: World, start_xy, end_xy, *, radius=constants.ROBOT_RADIUS_PX):
    """Return the fraction of a straight move a disc can make before it touches the world.

    Parameters
    ----------
    world : World
        The world.
    start_xy, end_xy : (..., 2) array_like
        Start and end of each disc centre's straight move, px; the start must be free.
    radius : float
        Disc radius, px.

    Returns
    -------
    ndarray, shape (...)
        The time of impact ``tau`` in ``[0, 1]``: the disc touches geometry first at
        ``start + tau (end - start)``; 1 when the whole move is free.

    Notes
    -----
    Continuous collision detection: the disc's centre is cast as a ray against the world grown
    by ``radius`` (see :func:`ray_cast`), so a zero-thickness wall stops a disc whatever its
    speed; nothing is sampled along the way.

    Examples
    --------
    >>> w = load_world("open")
    >>> float(swept_disc_toi(w, [100.0, 300.0], [600.0, 300.0], radius=17.5))
    0.765
    """
    p0 = _check_finite("start_xy", np.asarray(start_xy, dtype=float))
    p1 = _check_finite("end_xy", np.asarray(end_xy, dtype=float))
    move = p1 - p0
    length = numerics.hypot(move[..., 0], move[..., 1])
    t = ray_cast(world, p0, numerics.arctan2(move[..., 1], move[..., 0]), radius=radius)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(length > 0, t / length, 1.0)
    return np.clip(tau, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# Occupancy grids
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GridWorld:
    """An occupancy grid: square cells of side ``resolution`` px, True where occupied.

    Parameters
    ----------
    occupied : (H, W) array_like of bool
        Row ``i`` covers ``y`` in ``[i res, (i + 1) res)`` and column ``j`` covers ``x`` in
        ``[j res, (j + 1) res)``: row 0 is the bottom of the area (y up).
    resolution : float
        Cell side in px, positive; 1 for a pixel-based world.

    Examples
    --------
    >>> GridWorld(np.zeros((450, 500), dtype=bool)).size
    (500.0, 450.0)
    """

    occupied: np.ndarray
    resolution: float = 1.0

    def __post_init__(self):
        occ = np.array(self.occupied, dtype=bool)
        if occ.ndim != 2 or min(occ.shape) == 0:
            raise ValueError(f"`occupied` must be a non-empty 2-D array, got shape {occ.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"`resolution` must be finite and positive, got {self.resolution}")
        occ.setflags(write=False)
        object.__setattr__(self, "occupied", occ)

    @property
    def size(self) -> tuple[float, float]:
        """The area's ``(width, height)`` in px."""
        h, w = self.occupied.shape
        return (w * self.resolution, h * self.resolution)


def _traverse(occ, res, px, py, dx, dy, max_range):
    """Amanatides-Woo traversal, vectorised over rays: entry distance of the first occupied
    cell (or of leaving the grid), capped at ``max_range``."""
    h, w = occ.shape
    flat = occ.reshape(-1)
    ix = np.floor(px / res).astype(np.int64)
    iy = np.floor(py / res).astype(np.int64)
    step_x = np.where(dx > 0, 1, -1)
    step_y = np.where(dy > 0, 1, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        next_x = (ix + (dx > 0)) * res
        next_y = (iy + (dy > 0)) * res
        t_max_x = np.where(dx != 0, (next_x - px) / dx, np.inf)
        t_max_y = np.where(dy != 0, (next_y - py) / dy, np.inf)
        t_delta_x = np.where(dx != 0, res / np.abs(dx), np.inf)
        t_delta_y = np.where(dy != 0, res / np.abs(dy), np.inf)
    t_enter = np.zeros(px.shape)
    result = np.full(px.shape, float(max_range))
    live = np.arange(px.size)
    while live.size:
        cx, cy = ix[live], iy[live]
        outside = (cx < 0) | (cx >= w) | (cy < 0) | (cy >= h)
        hit = outside.copy()
        inside = ~outside
        hit[inside] = flat[cy[inside] * w + cx[inside]]
        te = t_enter[live]
        stop = hit | (te >= max_range)
        result[live[hit]] = np.minimum(te[hit], max_range)
        live = live[~stop]
        if not live.size:
            break
        go_x = t_max_x[live] < t_max_y[live]
        lx, ly = live[go_x], live[~go_x]
        t_enter[lx] = t_max_x[lx]
        ix[lx] += step_x[lx]
        t_max_x[lx] += t_delta_x[lx]
        t_enter[ly] = t_max_y[ly]
        iy[ly] += step_y[ly]
        t_max_y[ly] += t_delta_y[ly]
    return result


def grid_ray_cast(grid: GridWorld, origins, angles, *, max_range=np.inf):
    """Cast rays in an occupancy grid with the Amanatides-Woo traversal.

    Parameters
    ----------
    grid : GridWorld
        The grid; everything outside it counts as occupied (the area's walls).
    origins : (..., 2) array_like
        Ray origins in px.
    angles : (...) array_like
        Directions in rad, broadcast against ``origins[..., 0]``.
    max_range : float
        Longest distance returned, px; finite or inf.

    Returns
    -------
    ndarray
        Distance from the origin to where the ray enters its first occupied cell (0 when the
        origin's own cell is occupied), capped at ``max_range``.

    Raises
    ------
    ValueError
        If ``origins`` has no last axis of length 2 or ``max_range`` is negative or NaN.

    Notes
    -----
    The traversal of [2]_ visits exactly the cells a ray crosses, in order, stepping from one
    cell boundary to the next along whichever axis is nearer (``t_max``), each axis advancing by
    ``t_delta = res / |d|``. All rays advance together, one cell per loop iteration, so the loop
    runs about ``max_range / res`` times (at most ``sqrt(2)`` times that for diagonal rays).

    Examples
    --------
    >>> g = GridWorld(np.zeros((10, 10), dtype=bool))
    >>> grid_ray_cast(g, [[2.5, 2.5], [2.5, 2.5]], [0.0, np.pi]).tolist()
    [7.5, 2.5]
    """
    origins = np.asarray(origins, dtype=float)
    if origins.ndim == 0 or origins.shape[-1] != 2:
        raise ValueError(f"`origins` must have shape (..., 2), got shape {origins.shape}")
    if not max_range >= 0:
        raise ValueError(f"`max_range` must be non-negative, got {max_range}")
    angles = np.asarray(angles, dtype=float)
    shape = np.broadcast_shapes(origins.shape[:-1], angles.shape)
    px = np.broadcast_to(origins[..., 0], shape).reshape(-1).copy()
    py = np.broadcast_to(origins[..., 1], shape).reshape(-1).copy()
    ang = np.broadcast_to(angles, shape).reshape(-1)
    cap = max_range if math.isfinite(max_range) else 2.0 * sum(grid.size) + 1.0
    t = _traverse(
        grid.occupied, grid.resolution, px, py, numerics.cos(ang), numerics.sin(ang), cap
    )
    return np.minimum(t, max_range).reshape(shape)


def compare_casters(world: World, rng: np.random.Generator, *, n_rays=2000, resolution=1.0,
                    max_range=constants.SENSOR_MAX_RANGE_PX, clearance=2.0):  # fmt: skip
    """Cast the same random rays with both casters: the segment world and its rasterisation.

    Parameters
    ----------
    world : World
        The world.
    rng : numpy.random.Generator
        Draws the origins (uniform over the free area) and directions (uniform).
    n_rays : int
        Number of rays.
    resolution : float
        Cell side of the rasterisation, px.
    max_range : float
        Range cap of both casters, px.
    clearance : float
        Origins keep at least this distance from geometry, px (so their cell is free).

    Returns
    -------
    dict of ndarray
        ``origins (n, 2)``, ``angles (n,)``, ``segment (n,)`` and ``grid (n,)`` distances, and
        ``grid_point_gap (n,)``: the distance from the grid's hit point to the segment world's
        geometry (at most the cell diagonal for a ray that hits).

    Examples
    --------
    >>> out = compare_casters(load_world("open"), np.random.default_rng(0), n_rays=50)
    >>> bool(np.all(out["grid"] <= out["segment"] + 1e-9))
    True
    """
    grid = rasterise(world, resolution=resolution)
    pts = np.zeros((0, 2))
    while len(pts) < n_rays:
        cand = rng.uniform([0, 0], [world.width, world.height], size=(2 * n_rays, 2))
        pts = np.concatenate([pts, cand[disc_clearance(world, cand, radius=clearance) > 0]])
    origins = pts[:n_rays]
    angles = rng.uniform(-np.pi, np.pi, n_rays)
    seg = ray_cast(world, origins, angles, max_range=max_range)
    grd = grid_ray_cast(grid, origins, angles, max_range=max_range)
    d = np.stack([numerics.cos(angles), numerics.sin(angles)], axis=-1)
    gap = np.abs(disc_clearance(world, origins + grd[:, None] * d, radius=0.0))
    return {"origins": origins, "angles": angles, "segment": seg, "grid": grd,
            "grid_point_gap": gap}  # fmt: skip


def _supercover(occ, res, seg):
    """Mark every cell a segment passes through (the traversal along the segment itself)."""
    h, w = occ.shape
    for a, b in seg:
        e = b - a
        length = numerics.hypot_(*e)
        cells = {(math.floor(a[0] / res), math.floor(a[1] / res))}
        if length > 0:
            # Walk the segment's cells: sample at every crossing of a cell boundary.
            ts = [0.0, 1.0]
            for k in (0, 1):
                if e[k] != 0:
                    lo, hi = sorted((a[k], b[k]))
                    lines = np.arange(math.ceil(lo / res), math.floor(hi / res) + 1) * res
                    ts.extend(((lines - a[k]) / e[k]).tolist())
            ts = np.unique(np.clip(ts, 0.0, 1.0))
            mids = np.concatenate([ts, 0.5 * (ts[1:] + ts[:-1])])
            pts = a + mids[:, None] * e
            cells.update(zip(*np.floor(pts / res).astype(int).T.tolist(), strict=True))
            # A crossing exactly at a cell corner touches the diagonal neighbours too.
            for p in a + ts[:, None] * e:
                q = p / res
                if np.all(np.abs(q - np.round(q)) < 1e-9):
                    i, j = np.round(q).astype(int)
                    cells.update({(i - 1, j - 1), (i, j - 1), (i - 1, j), (i, j)})
        for i, j in cells:
            if 0 <= i < w and 0 <= j < h:
                occ[j, i] = True


def rasterise(world: World, *, resolution=1.0) -> GridWorld:
    """Rasterise a segment world into an occupancy grid.

    Parameters
    ----------
    world : World
        The world; its area is divided into ``ceil(width / res) x ceil(height / res)`` cells.
    resolution : float
        Cell side in px, positive.

    Returns
    -------
    GridWorld
        A cell is occupied when its centre lies inside a solid obstacle or when any interior
        wall or obstacle outline passes through it (a conservative "supercover": every point
        of geometry lies in an occupied cell, so zero-thickness walls stay closed). The
        boundary walls are the grid's own edges, since outside the grid counts as occupied.

    Raises
    ------
    ValueError
        If ``resolution`` is not positive.

    Examples
    --------
    >>> g = rasterise(load_world("open"))
    >>> g.occupied.shape, int(g.occupied.sum())
    ((450, 500), 0)
    """
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"`resolution` must be finite and positive, got {resolution}")
    w = math.ceil(world.width / resolution)
    h = math.ceil(world.height / resolution)
    xs = (np.arange(w) + 0.5) * resolution
    ys = (np.arange(h) + 0.5) * resolution
    centres = np.stack(np.meshgrid(xs, ys), axis=-1)
    occ = np.array(point_in_obstacle(world, centres))
    lo = np.stack(np.meshgrid(np.arange(w), np.arange(h)), axis=-1) * resolution
    for x, y, r in world.circles:
        # A cell meets the circle's outline when its nearest point is within r of the centre
        # and its farthest corner is not.
        near = np.clip([x, y], lo, lo + resolution) - [x, y]
        far = np.maximum(np.abs(lo - [x, y]), np.abs(lo + resolution - [x, y]))
        occ |= (numerics.hypot(near[..., 0], near[..., 1]) <= r) & (
            numerics.hypot(far[..., 0], far[..., 1]) >= r
        )
    # The boundary walls are the grid's edges: outside the grid counts as occupied.
    _supercover(occ, resolution, world.interior_segments)
    return GridWorld(occ, resolution)


def load_grid_png(path, *, resolution=1.0, threshold=0.5) -> GridWorld:
    """Load an occupancy grid from an image: dark pixels are occupied.

    Parameters
    ----------
    path : str or os.PathLike
        A PNG file; one pixel is one cell. The image's top row is the top of the area.
    resolution : float
        Cell side in px.
    threshold : float
        A pixel whose grey level (0 black to 1 white) is below this is occupied.

    Returns
    -------
    GridWorld
        The grid, with row 0 at the bottom (y up).

    Raises
    ------
    ValueError
        If ``threshold`` is outside (0, 1] or the file cannot be read as an image.

    Examples
    --------
    >>> import tempfile, os
    >>> g = GridWorld(np.eye(4, dtype=bool))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_grid_png(g, os.path.join(d, "g.png"))
    ...     bool(np.array_equal(load_grid_png(os.path.join(d, "g.png")).occupied, g.occupied))
    True
    """
    from PIL import Image, UnidentifiedImageError

    if not (0 < threshold <= 1):
        raise ValueError(f"`threshold` must be in (0, 1], got {threshold}")
    try:
        with Image.open(path) as img:
            grey = np.asarray(img.convert("L"), dtype=float) / 255.0
    except (OSError, UnidentifiedImageError) as exc:
        raise ValueError(f"{path}: cannot read the image: {exc}") from exc
    return GridWorld(grey[::-1] < threshold, resolution)


def save_grid_png(grid: GridWorld, path) -> None:
    """Save an occupancy grid as a black-and-white PNG (black occupied, top row = top).

    Parameters
    ----------
    grid : GridWorld
        The grid.
    path : str or os.PathLike
        Where to write the PNG.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_grid_png(GridWorld(np.zeros((3, 3), dtype=bool)), os.path.join(d, "x.png"))
    """
    from PIL import Image

    img = np.where(grid.occupied[::-1], 0, 255).astype(np.uint8)
    Image.fromarray(img, mode="L").save(path, format="PNG")
