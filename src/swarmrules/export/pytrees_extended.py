"""py_trees nodes of the extended grammar (issue 12; docs/model.md, "The extended grammar").

Like ``pytrees_leaves`` (whose nine action leaves it reuses), this module imports only
the standard library, py_trees and ``pytrees_leaves``, because the exported script holds
a copy of both. A tree is built from a nested list, ``TREE``-style:
``["fallback", ["sequence", ["near_wall", 1.0], ["avoid_walls", 1.0]], ["alignment", 2.0]]``
(a composite is its kind and its children; a leaf its name and parameters, distances in
steps, the distance moved in one tick, angles in degrees). Sequence is
``py_trees.composites.Sequence`` and Fallback ``py_trees.composites.Selector``, both
memory=False; conditions return SUCCESS or FAILURE; actions always SUCCESS.

One tick for one agent (``ExtendedController.tick_agent`` does all but 4):

1. the host writes on the blackboard, under ``namespace``: ``position`` (x, y), ``others``
   (the other agents' (x, y)), ``facing`` (the agent's heading state, a unit vector: the
   direction of its last step longer than 1e-3 of a full step), ``others_facing`` (the
   others' in the same order), ``heading`` (radians in [0, 2 pi): the angle ``random``
   follows and the draw that sets ``noise``'s turn) and ``last_step`` (the agent's
   actual displacement last tick, inertia's state; a full step along ``facing`` at the
   start);
2. ``desired`` is reset to (0, 0), ``stop`` to False, ``max_turn`` to infinity and
   ``noise`` and ``inertia`` to 0, and the root is ticked: vector actions add their unit
   (or zero) vector to ``desired`` (also under a branch that later fails), ``stop`` sets
   ``stop``, ``limit_turn`` lowers ``max_turn``, ``noise`` and ``inertia`` raise theirs;
3. the step: none if ``stop``; else none if ``|desired| < 1e-9``, or a full step (speed
   x tick) along ``desired`` turned by (heading / 2 pi - 1/2) x ``noise``, then back
   towards ``facing`` to at most ``max_turn`` from it; then, with inertia m, m x
   ``last_step`` + (1 - m) x that step;
4. the host carries the steps out. **Collisions**: the simulator moves the agents one at
   a time, front first (furthest ahead along its own step from the swarm's centroid),
   each to its destination if free, else until it first touches another agent and then
   sliding along it if the end of the slide is free, inside the walls (centres within
   [r, W - r]) or wrapped on a torus (docs/model.md, "Simulation"). That needs every
   agent's step, so it is the host's (or, on robots, the bodies') part: a controller
   gives its agent's step only. ``next_facing`` updates the heading state afterwards;
   the actual displacement (the minimum image on a torus) is the next ``last_step``.

The arithmetic is the simulator's (``simulation/extended.py``), operation for operation,
except that the nine paper actions are summed in tick order rather than in the kernel's
fixed order (a difference in the last bits).
"""

from __future__ import annotations

import math
import random

import py_trees

from swarmrules.export.pytrees_leaves import (
    LEAF_CLASSES,
    NAMESPACE,
    SENSING_DISTANCE,
    Period,
    Point,
    add_to_desired,
    image,
    separation_vector,
    unit_or_zero,
)

MIN_NORM = 1e-9  # a summed vector shorter than this means "stay"
MOVED = 1e-3  # a step shorter than this fraction of a full step keeps the heading
COMPOSITES = ("sequence", "fallback")
READ = py_trees.common.Access.READ
WRITE = py_trees.common.Access.WRITE


class SwarmNode(py_trees.behaviour.Behaviour):
    """A condition or action of the extended grammar; parameters are its arguments:
    distances ``d`` (centre to centre), counts ``k``, angles ``a``/``t`` in degrees."""

    node = ""  # the name in swarmrules, e.g. "near_wall"
    params: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()

    def __init__(
        self,
        *values: float,
        name: str | None = None,
        namespace: str = NAMESPACE,
        arena: Point = (8.0, 8.0),
        period: Period = None,
    ) -> None:
        if len(values) != len(self.params):
            raise ValueError(f"{self.node} takes {len(self.params)} parameter(s): {self.params}")
        self.values = tuple(float(v) for v in values)
        shown = ",".join(f"{v:g}" for v in self.values)
        super().__init__(name or (f"{self.node}[{shown}]" if shown else self.node))
        self.arena = (float(arena[0]), float(arena[1]))
        self.period = None if period is None else (float(period[0]), float(period[1]))
        self.blackboard = self.attach_blackboard_client(name=self.name, namespace=namespace)
        for key in ("position", "others", "facing", "others_facing"):
            self.blackboard.register_key(key=key, access=READ)
        for key in self.writes:
            self.blackboard.register_key(key=key, access=WRITE)

    def _within(self, d: float) -> tuple[int, float, float]:
        """How many others lie within centre distance d, and the sum of their offsets."""
        xi, yi = self.blackboard.position
        count, ox, oy = 0, 0.0, 0.0
        for x, y in self.blackboard.others:
            dx = image(float(x) - xi, self.period, 0)
            dy = image(float(y) - yi, self.period, 1)
            if dx * dx + dy * dy <= d * d:
                count += 1
                ox += dx
                oy += dy
        return count, ox, oy

    def _facing_sum(self, d: float, itself: bool) -> tuple[float, float, int]:
        """Sum of the headings of the others within d (and its own when ``itself``)."""
        xi, yi = self.blackboard.position
        sx, sy = self.blackboard.facing if itself else (0.0, 0.0)
        count = 0
        for (x, y), (hx, hy) in zip(
            self.blackboard.others, self.blackboard.others_facing, strict=True
        ):
            dx = image(float(x) - xi, self.period, 0)
            dy = image(float(y) - yi, self.period, 1)
            if dx * dx + dy * dy <= d * d:
                sx += hx
                sy += hy
                count += 1
        return sx, sy, count

    def _wall_distance(self) -> float:
        x, y = self.blackboard.position
        return min(min(x, self.arena[0] - x), min(y, self.arena[1] - y))


class Condition(SwarmNode):
    """SUCCESS when ``holds()``, else FAILURE; reads the previous frame's state."""

    def holds(self) -> bool:
        raise NotImplementedError

    def update(self) -> py_trees.common.Status:
        ok = self.holds()
        self.feedback_message = "holds" if ok else "does not hold"
        return py_trees.common.Status.SUCCESS if ok else py_trees.common.Status.FAILURE


class NeighbourWithin(Condition):
    """Another agent's centre within d."""

    node, params = "neighbour_within", ("d",)

    def holds(self) -> bool:
        return self._within(self.values[0])[0] > 0


class NeighboursAtLeast(Condition):
    """At least k other agents within d."""

    node, params = "neighbours_at_least", ("k", "d")

    def holds(self) -> bool:
        return self._within(self.values[1])[0] >= self.values[0]


class Alone(Condition):
    """No other agent within d."""

    node, params = "alone", ("d",)

    def holds(self) -> bool:
        return self._within(self.values[0])[0] == 0


class NearWall(Condition):
    """The centre closer than d to a wall (never on a torus)."""

    node, params = "near_wall", ("d",)

    def holds(self) -> bool:
        return self.period is None and self._wall_distance() < self.values[0]


class Misaligned(Condition):
    """The mean heading of the others within d is more than a from the agent's own
    (FAILURE with no neighbour, or when their headings cancel)."""

    node, params = "misaligned", ("a", "d")

    def holds(self) -> bool:
        sx, sy, count = self._facing_sum(self.values[1], False)
        ux, uy = unit_or_zero(sx, sy)
        if count == 0 or (ux == 0.0 and uy == 0.0):
            return False
        hx, hy = self.blackboard.facing
        return ux * hx + uy * hy < math.cos(math.radians(self.values[0]))


class VectorAction(SwarmNode):
    """Adds ``vector()`` to ``desired``; always SUCCESS."""

    writes = ("desired",)

    def vector(self) -> Point:
        raise NotImplementedError

    def update(self) -> py_trees.common.Status:
        return add_to_desired(self, self.vector())


class Alignment(VectorAction):
    """The unit mean heading of the agents within d, its own included (Vicsek)."""

    node, params = "alignment", ("d",)

    def vector(self) -> Point:
        sx, sy, _ = self._facing_sum(self.values[0], True)
        return unit_or_zero(sx, sy)


class Cohesion(VectorAction):
    """Towards the centroid of the others within d (zero if none)."""

    node, params = "cohesion", ("d",)

    def vector(self) -> Point:
        count, ox, oy = self._within(self.values[0])
        return unit_or_zero(ox / count, oy / count) if count else (0.0, 0.0)


class SeparationWithin(VectorAction):
    """The paper's separation with range d: away from the others within d."""

    node, params = "separation_within", ("d",)

    def vector(self) -> Point:
        bb = self.blackboard
        return separation_vector(bb.position, bb.others, self.values[0], self.period)


class KeepHeading(VectorAction):
    """The agent's own heading (persistence)."""

    node = "keep_heading"

    def vector(self) -> Point:
        hx, hy = self.blackboard.facing
        return float(hx), float(hy)


class AvoidWalls(VectorAction):
    """The unit sum of the inward normals of the walls closer than d (zero on a torus)."""

    node, params = "avoid_walls", ("d",)

    def vector(self) -> Point:
        if self.period is not None:
            return 0.0, 0.0
        x, y = self.blackboard.position
        (d,), (w, h) = self.values, self.arena
        wx = (1.0 if x < d else 0.0) - (1.0 if w - x < d else 0.0)
        wy = (1.0 if y < d else 0.0) - (1.0 if h - y < d else 0.0)
        return unit_or_zero(wx, wy)


class Stop(SwarmNode):
    """The agent does not move this tick; SUCCESS."""

    node, writes = "stop", ("stop",)

    def update(self) -> py_trees.common.Status:
        self.blackboard.stop = True
        return py_trees.common.Status.SUCCESS


class LimitTurn(SwarmNode):
    """The step is turned back towards the heading to at most t from it (the smallest
    bound executed wins); SUCCESS."""

    node, params, writes = "limit_turn", ("t",), ("max_turn",)

    def update(self) -> py_trees.common.Status:
        bound = math.radians(self.values[0])
        self.blackboard.max_turn = min(self.blackboard.max_turn, bound)
        return py_trees.common.Status.SUCCESS


class Noise(SwarmNode):
    """Vicsek's noise: the step is turned by an angle uniform within +-e/2, taken from
    the tick's ``heading`` h (the one `random` follows) as (h / 2 pi - 1/2) e; the widest
    noise executed wins; SUCCESS."""

    node, params, writes = "noise", ("e",), ("noise",)

    def update(self) -> py_trees.common.Status:
        width = math.radians(self.values[0])
        self.blackboard.noise = max(self.blackboard.noise, width)
        return py_trees.common.Status.SUCCESS


class Inertia(SwarmNode):
    """The agent keeps a share m of its last displacement (``last_step``): it moves
    m x that + (1 - m) x its step without it; the largest share executed wins; SUCCESS."""

    node, params, writes = "inertia", ("m",), ("inertia",)

    def update(self) -> py_trees.common.Status:
        self.blackboard.inertia = max(self.blackboard.inertia, self.values[0])
        return py_trees.common.Status.SUCCESS


NODE_CLASSES: dict[str, type[SwarmNode]] = {
    cls.node: cls
    for cls in (
        NeighbourWithin,
        NeighboursAtLeast,
        Alone,
        NearWall,
        Misaligned,
        Alignment,
        Cohesion,
        SeparationWithin,
        KeepHeading,
        AvoidWalls,
        Stop,
        LimitTurn,
        Noise,
        Inertia,
    )
}


def turn(hx: float, hy: float, ux: float, uy: float, bound: float) -> Point:
    """The direction (ux, uy) turned back towards the heading (hx, hy) to at most
    ``bound`` radians from it."""
    angle = math.atan2(hx * uy - hy * ux, hx * ux + hy * uy)
    if abs(angle) <= bound:
        return ux, uy
    b = bound if angle > 0 else -bound
    return hx * math.cos(b) - hy * math.sin(b), hx * math.sin(b) + hy * math.cos(b)


def rotate(ux: float, uy: float, angle: float) -> Point:
    c = math.cos(angle)
    s = math.sin(angle)
    return ux * c - uy * s, ux * s + uy * c


def next_facing(facing: Point, step: Point, full_step: float) -> Point:
    """The heading state after a tick whose actual displacement was ``step`` (the
    minimum image on a torus): its direction when longer than 1e-3 of a full step."""
    dx, dy = step
    length = math.sqrt(dx * dx + dy * dy)
    if length > MOVED * full_step:
        return dx / length, dy / length
    return facing


class ExtendedController:
    """An extended tree as py_trees behaviours (``root``) and the host side of a tick."""

    def __init__(
        self,
        root: py_trees.behaviour.Behaviour,
        *,
        speed: float = 1.0,
        tick: float = 1.0,
        namespace: str = NAMESPACE,
        seed: int | None = None,
    ) -> None:
        self.root = root
        self.speed = float(speed)
        self.tick = float(tick)
        self.rng = random.Random(seed)
        self.blackboard = py_trees.blackboard.Client(name="ExtendedController", namespace=namespace)
        keys = ("position", "others", "facing", "others_facing", "heading", "last_step")
        for key in (*keys, "desired", "stop", "max_turn", "noise", "inertia"):
            self.blackboard.register_key(key=key, access=WRITE)

    def tick_agent(
        self,
        position: Point,
        others: list[Point],
        facing: Point,
        others_facing: list[Point],
        heading: float | None = None,
        last_step: Point | None = None,
    ) -> tuple[py_trees.common.Status, Point]:
        """One tick for one agent: (the root's status, the agent's step (dx, dy)).
        ``heading`` (radians) is what `random` follows and what sets `noise`'s turn; None
        draws one uniformly. ``last_step`` is the agent's actual displacement last tick
        (inertia's state; the minimum image on a torus); None: a full step along
        ``facing``, the simulator's start."""
        if heading is None:
            heading = self.rng.uniform(0.0, 2.0 * math.pi)
        if last_step is None:
            full = self.speed * self.tick
            last_step = (float(facing[0]) * full, float(facing[1]) * full)
        bb = self.blackboard
        bb.position = (float(position[0]), float(position[1]))
        bb.others = [(float(x), float(y)) for x, y in others]
        bb.facing = (float(facing[0]), float(facing[1]))
        bb.others_facing = [(float(x), float(y)) for x, y in others_facing]
        bb.heading = float(heading)
        bb.last_step = (float(last_step[0]), float(last_step[1]))
        bb.desired, bb.stop, bb.max_turn = (0.0, 0.0), False, math.inf
        bb.noise, bb.inertia = 0.0, 0.0
        self.root.tick_once()
        return self.root.status, self.step()

    def step(self) -> Point:
        """The step of the last tick: none if stopped; else a full step along
        ``desired`` (none if it is shorter than 1e-9), turned by the noise, then bounded,
        then blended with the last step by inertia."""
        bb = self.blackboard
        if bb.stop:
            return 0.0, 0.0
        sx, sy = bb.desired
        norm = math.sqrt(sx * sx + sy * sy)
        dx, dy = 0.0, 0.0
        if norm >= MIN_NORM:
            dx, dy = (self.speed * sx / norm) * self.tick, (self.speed * sy / norm) * self.tick
        if norm >= MIN_NORM and (bb.max_turn < math.inf or bb.noise > 0.0):
            ux, uy = sx / norm, sy / norm
            if bb.noise > 0.0:  # the simulator's headings lie in [0, 2 pi)
                h = bb.heading % (2.0 * math.pi)
                ux, uy = rotate(ux, uy, (h / (2.0 * math.pi) - 0.5) * bb.noise)
            if bb.max_turn < math.inf:
                hx, hy = bb.facing
                ux, uy = turn(hx, hy, ux, uy, bb.max_turn)
            dx, dy = (self.speed * ux) * self.tick, (self.speed * uy) * self.tick
        if bb.inertia > 0.0:
            keep, (lx, ly) = bb.inertia, bb.last_step
            dx, dy = keep * lx + (1.0 - keep) * dx, keep * ly + (1.0 - keep) * dy
        return dx, dy


def build_node(
    spec: list,
    *,
    scale: float = 1.0,
    sensing: float = SENSING_DISTANCE,
    perception: float = math.inf,
    arena: Point = (8.0, 8.0),
    period: Period = None,
    namespace: str = NAMESPACE,
) -> py_trees.behaviour.Behaviour:
    """The behaviour of a nested-list tree. Its distances, in steps, are multiplied by
    ``scale`` (the length of a step, speed x tick, as the simulator does); ``sensing``
    (separation's centre distance), ``perception`` (of aggregation, dispersion,
    clustering), ``arena`` and ``period`` are in world units."""
    kind, *rest = spec
    if kind in COMPOSITES:
        if not rest:
            raise ValueError(f"a {kind} needs children")
        opts = {"scale": scale, "sensing": sensing, "perception": perception}
        opts |= {"arena": arena, "period": period, "namespace": namespace}
        children = [build_node(c, **opts) for c in rest]
        cls = py_trees.composites.Sequence if kind == "sequence" else py_trees.composites.Selector
        return cls(name=kind, memory=False, children=children)
    if kind in LEAF_CLASSES and not kind.startswith("_") and not rest:
        paper = LEAF_CLASSES[kind]
        return paper(namespace=namespace, sensing=sensing, perception=perception, period=period)
    if kind not in NODE_CLASSES:
        raise ValueError(f"unknown node {kind!r}")
    cls = NODE_CLASSES[kind]
    if len(rest) != len(cls.params):
        raise ValueError(f"{kind} takes {len(cls.params)} parameter(s), got {len(rest)}")
    values = [v * scale if p == "d" else v for p, v in zip(cls.params, rest, strict=True)]
    name = f"{kind}[{','.join(f'{v:g}' for v in rest)}]" if rest else kind
    return cls(*values, name=name, arena=arena, period=period, namespace=namespace)


def build_extended(
    spec: list, *, speed: float = 1.0, tick: float = 1.0, seed: int | None = None, **world
) -> ExtendedController:
    """The controller of a nested-list tree (``build_node``'s ``world`` keywords; the
    step length ``scale`` is speed x tick unless given); a bare leaf is a one-leaf
    Sequence."""
    world.setdefault("scale", speed * tick)
    if spec[0] not in COMPOSITES:
        spec = ["sequence", spec]
    root = build_node(spec, **world)
    namespace = world.get("namespace", NAMESPACE)
    return ExtendedController(root, speed=speed, tick=tick, namespace=namespace, seed=seed)


def demo_extended(controller: ExtendedController) -> None:
    """Print the tree and tick it once on a small example neighbourhood."""
    print(py_trees.display.unicode_tree(controller.root, show_status=False))
    others = [(1.5, 1.0), (1.0, 2.2), (3.0, 0.5), (4.0, 4.0)]
    facing = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
    status, (x, y) = controller.tick_agent((1.0, 1.0), others, (1.0, 0.0), facing, 0.0)
    print(f"agent at (1.0, 1.0) facing east, heading 0: {status.value}, step ({x:.4f}, {y:.4f})")
    print(py_trees.display.unicode_tree(controller.root, show_status=True))
