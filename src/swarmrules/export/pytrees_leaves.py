"""py_trees leaves for the nine swarm actions (SPEC §1), and the Sequence that ticks them.

This module is self-contained on purpose: it imports only the standard library and
py_trees, because ``swarmrules export --format pytrees`` copies its source into the
exported script, so a robot can run the tree with py_trees alone.

One tick for one agent:

1. the host writes the agent's neighbourhood on the blackboard, under ``namespace``:
   ``position`` (x, y) of the agent itself, ``others`` the (x, y) of every *other* agent,
   and ``heading`` (radians) for the `random` action;
2. the controller (a ``py_trees.composites.Sequence``, memory=False) resets ``desired``
   to (0, 0) and ticks its leaves left to right;
3. each leaf adds its unit vector (or the zero vector) to ``desired`` and returns
   SUCCESS; the test-only ``Failing`` leaf returns FAILURE, which stops the Sequence;
4. the host reads ``desired``: the agent moves along it at full speed, or stays put when
   its norm is below 1e-9.

``SwarmController.tick_agent`` does 1, 2 and 4 in one call. The arithmetic is that of
the simulator's kernels, operation for operation.
"""

from __future__ import annotations

import math
import random

import py_trees

NAMESPACE = "/swarmrules"
DIAGONAL = 1.0 / math.sqrt(2.0)
COINCIDENT = 1e-12  # two centres closer than this have no direction between them
SENSING_DISTANCE = 1.0  # centre to centre: 0.5 m edge to edge plus two radii of 0.25 m

Point = tuple[float, float]
Period = tuple[float, float] | None  # None: solid walls; (W, H): a torus


def image(d: float, period: Period, axis: int) -> float:
    """The minimum image of a displacement component along ``axis`` (0: x, 1: y) on a
    torus, ``d`` itself with walls (the simulator's ``kernels._image``)."""
    if period is None:
        return d
    length = period[axis]
    half = 0.5 * length
    return d - length if d > half else (d + length if d < -half else d)


def unit_or_zero(x: float, y: float) -> Point:
    """(x, y) scaled to length 1, or (0, 0) when it is shorter than ``COINCIDENT``."""
    norm = math.sqrt(x * x + y * y)
    if norm < COINCIDENT:
        return 0.0, 0.0
    return x / norm, y / norm


def add_to_desired(leaf: py_trees.behaviour.Behaviour, vector: Point) -> py_trees.common.Status:
    """Add ``vector`` to the leaf's blackboard entry ``desired``: SUCCESS."""
    vx, vy = vector
    dx, dy = leaf.blackboard.desired
    leaf.blackboard.desired = (dx + vx, dy + vy)
    leaf.feedback_message = f"added ({vx:.3f}, {vy:.3f})"
    return py_trees.common.Status.SUCCESS


def separation_vector(me: Point, others, reach: float, period: Period) -> Point:
    """unit(sum of unit(p_i - p_j)) over the others within centre distance ``reach``
    (coincident ones skipped), as the simulator's separation sums."""
    xi, yi = me
    limit2 = reach * reach
    sx = 0.0
    sy = 0.0
    for x, y in others:
        dx = image(xi - float(x), period, 0)
        dy = image(yi - float(y), period, 1)
        d2 = dx * dx + dy * dy
        if d2 <= limit2 and d2 >= COINCIDENT * COINCIDENT:
            d = math.sqrt(d2)
            sx += dx / d
            sy += dy / d
    return unit_or_zero(sx, sy)


class SwarmAction(py_trees.behaviour.Behaviour):
    """A leaf that adds the unit vector of one action to the agent's desired motion."""

    action = ""  # the action's name in swarmrules, e.g. "north_east"

    def __init__(
        self,
        name: str | None = None,
        *,
        namespace: str = NAMESPACE,
        sensing: float = SENSING_DISTANCE,
        perception: float = math.inf,
        period: Period = None,
    ) -> None:
        super().__init__(name or self.action)
        self.sensing = float(sensing)
        self.perception = float(perception)
        self.period = None if period is None else (float(period[0]), float(period[1]))
        self.blackboard = self.attach_blackboard_client(name=self.name, namespace=namespace)
        for key in self.reads():
            self.blackboard.register_key(key=key, access=py_trees.common.Access.READ)
        self.blackboard.register_key(key="desired", access=py_trees.common.Access.WRITE)

    def reads(self) -> tuple[str, ...]:
        """Blackboard keys this leaf reads."""
        return ("position", "others")

    def vector(self) -> Point:
        """The unit vector (or zero vector) this action contributes now."""
        raise NotImplementedError

    def update(self) -> py_trees.common.Status:
        """Add this action's vector to ``desired``; always SUCCESS."""
        return add_to_desired(self, self.vector())

    def _me(self) -> Point:
        x, y = self.blackboard.position
        return float(x), float(y)

    def _perceived(self) -> list[Point]:
        """The other agents within perception range (all of them by default), each as
        its offset from this agent (the minimum image on a torus)."""
        xi, yi = self._me()
        limit2 = self.perception * self.perception
        out = []
        for x, y in self.blackboard.others:
            dx = image(float(x) - xi, self.period, 0)
            dy = image(float(y) - yi, self.period, 1)
            if dx * dx + dy * dy <= limit2:
                out.append((dx, dy))
        return out

    def _to_centroid(self) -> Point:
        """Unit vector towards the centroid of the perceived other agents (of their
        nearest images on a torus)."""
        xi, yi = self._me()
        limit2 = self.perception * self.perception
        sx = 0.0
        sy = 0.0
        count = 0
        for x, y in self.blackboard.others:
            x, y = float(x), float(y)
            dx = image(xi - x, self.period, 0)
            dy = image(yi - y, self.period, 1)
            if dx * dx + dy * dy <= limit2:
                # the simulator's sums: the position itself, or its image (xi - dx)
                sx += x if self.period is None else xi - dx
                sy += y if self.period is None else yi - dy
                count += 1
        if not count:
            return 0.0, 0.0
        return unit_or_zero(sx / count - xi, sy / count - yi)


class Aggregation(SwarmAction):
    """Towards the centroid of all other agents."""

    action = "aggregation"

    def vector(self) -> Point:
        return self._to_centroid()


class Dispersion(SwarmAction):
    """Away from the centroid of all other agents."""

    action = "dispersion"

    def vector(self) -> Point:
        x, y = self._to_centroid()
        return -x, -y


class Separation(SwarmAction):
    """Away from the neighbours within sensing distance: unit(sum of unit(p_i - p_j))."""

    action = "separation"

    def vector(self) -> Point:
        return separation_vector(self._me(), self.blackboard.others, self.sensing, self.period)


class Clustering(SwarmAction):
    """Towards the nearest other agent (ties: the first one listed)."""

    action = "clustering"

    def vector(self) -> Point:
        best = math.inf
        bx = by = 0.0
        for dx, dy in self._perceived():
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, bx, by = d2, dx, dy
        if best < COINCIDENT * COINCIDENT or best == math.inf:
            return 0.0, 0.0
        d = math.sqrt(best)
        return bx / d, by / d


class Random(SwarmAction):
    """Along the heading on the blackboard (the host draws a fresh one each tick)."""

    action = "random"

    def reads(self) -> tuple[str, ...]:
        return ("heading",)

    def vector(self) -> Point:
        heading = float(self.blackboard.heading)
        return math.cos(heading), math.sin(heading)


class _Fixed(SwarmAction):
    """A constant direction; reads nothing."""

    direction: Point = (0.0, 0.0)

    def reads(self) -> tuple[str, ...]:
        return ()

    def vector(self) -> Point:
        return self.direction


class NorthEast(_Fixed):
    """(1, 1) / sqrt(2); north is +y."""

    action = "north_east"
    direction = (DIAGONAL, DIAGONAL)


class NorthWest(_Fixed):
    """(-1, 1) / sqrt(2)."""

    action = "north_west"
    direction = (-DIAGONAL, DIAGONAL)


class SouthEast(_Fixed):
    """(1, -1) / sqrt(2)."""

    action = "south_east"
    direction = (DIAGONAL, -DIAGONAL)


class SouthWest(_Fixed):
    """(-1, -1) / sqrt(2)."""

    action = "south_west"
    direction = (-DIAGONAL, -DIAGONAL)


class Failing(SwarmAction):
    """Test-only leaf: contributes nothing and returns FAILURE, stopping the Sequence."""

    action = "_failing"

    def reads(self) -> tuple[str, ...]:
        return ()

    def update(self) -> py_trees.common.Status:
        self.feedback_message = "failed"
        return py_trees.common.Status.FAILURE


LEAF_CLASSES: dict[str, type[SwarmAction]] = {
    cls.action: cls
    for cls in (
        Aggregation,
        Dispersion,
        Separation,
        Clustering,
        Random,
        NorthEast,
        NorthWest,
        SouthEast,
        SouthWest,
        Failing,
    )
}


class SwarmController(py_trees.composites.Sequence):
    """The controller: a Sequence (memory=False) of ``SwarmAction`` leaves.

    Each tick starts by resetting ``desired`` to (0, 0) (py_trees calls ``initialise``
    whenever a Sequence that is not RUNNING is ticked, which is every tick here).
    """

    def __init__(
        self,
        children: list[SwarmAction],
        *,
        name: str = "SwarmController",
        namespace: str = NAMESPACE,
        seed: int | None = None,
    ) -> None:
        super().__init__(name=name, memory=False, children=children)
        self.rng = random.Random(seed)
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        for key in ("position", "others", "heading", "desired"):
            self.blackboard.register_key(key=key, access=py_trees.common.Access.WRITE)

    def initialise(self) -> None:
        """Start the tick with no desired motion."""
        self.blackboard.desired = (0.0, 0.0)

    def tick_agent(
        self, position: Point, others: list[Point], heading: float | None = None
    ) -> tuple[py_trees.common.Status, Point]:
        """One tick for one agent: (status, summed desired vector).

        ``heading`` (radians) is what `random` follows; None draws a fresh one uniformly.
        """
        if heading is None:
            heading = self.rng.uniform(0.0, 2.0 * math.pi)
        self.blackboard.position = (float(position[0]), float(position[1]))
        self.blackboard.others = [(float(x), float(y)) for x, y in others]
        self.blackboard.heading = float(heading)
        self.tick_once()
        return self.status, self.blackboard.desired


def build_controller(
    actions: list[str],
    *,
    sensing: float = SENSING_DISTANCE,
    perception: float = math.inf,
    namespace: str = NAMESPACE,
    seed: int | None = None,
) -> SwarmController:
    """A controller from action names, e.g. ``["aggregation", "random"]``."""
    unknown = [a for a in actions if a not in LEAF_CLASSES]
    if unknown or not actions:
        raise ValueError(f"unknown actions {unknown}; valid: {sorted(LEAF_CLASSES)}")
    leaves = [
        LEAF_CLASSES[a](namespace=namespace, sensing=sensing, perception=perception)
        for a in actions
    ]
    return SwarmController(leaves, namespace=namespace, seed=seed)


def demo(controller: SwarmController) -> None:
    """Print the tree and tick it once on a small example neighbourhood."""
    print(py_trees.display.unicode_tree(controller, show_status=False))
    others = [(1.5, 1.0), (1.0, 2.2), (3.0, 0.5), (4.0, 4.0)]
    status, (x, y) = controller.tick_agent((1.0, 1.0), others, heading=0.0)
    print(f"agent at (1.0, 1.0), heading 0: {status.value}, desired motion ({x:.4f}, {y:.4f})")
    print(py_trees.display.unicode_tree(controller, show_status=True))
