"""One PyBullet client per simulator: bodies by name, bounded settling, no global state."""

from __future__ import annotations

import contextlib
import os
import socket
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp._lazy import quiet_output

with quiet_output():  # PyBullet prints its build time on import
    import pybullet
    import pybullet_data
    from pybullet_utils import bullet_client

__all__ = ["TABLE_COLOR", "SavedState", "SettleResult", "Simulator", "display_problem"]

CONNECTION_MODES = {"direct": pybullet.DIRECT, "gui": pybullet.GUI}
TABLE_COLOR = (0.72, 0.72, 0.70, 1.0)  # RGBA of the table top
X_PROBE_TIMEOUT = 1.0  # seconds to wait for an X server to accept a connection


def display_problem() -> str | None:
    """Why PyBullet's GUI cannot open a window here, or None where it can.

    On Linux the GUI needs an X server (``$DISPLAY``); without one PyBullet prints "cannot connect
    to X server" and sleeps forever, so the server is probed first: its socket for a local display
    (``:0``), TCP port 6000 + n for ``host:n``. Other systems are assumed to have a display.
    """
    if not sys.platform.startswith("linux"):
        return None
    display = os.environ.get("DISPLAY", "")
    if not display:
        return "no display: $DISPLAY is not set"
    host, _, rest = display.rpartition(":")
    number = rest.split(".", 1)[0]
    if not number.isdigit():
        return f"$DISPLAY {display!r} is not of the form [host]:n"
    try:
        if host in ("", "unix"):
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as probe:
                probe.settimeout(X_PROBE_TIMEOUT)
                probe.connect(f"/tmp/.X11-unix/X{number}")
        else:
            socket.create_connection((host, 6000 + int(number)), timeout=X_PROBE_TIMEOUT).close()
    except OSError as error:
        return f"no X server answers at $DISPLAY {display!r} ({error})"
    return None


@dataclass(frozen=True)
class SettleResult:
    """Outcome of :meth:`Simulator.settle`: steps taken and whether everything came to rest."""

    steps: int
    at_rest: bool


@dataclass(frozen=True)
class SavedState:
    """A world state kept by :meth:`Simulator.save_state`: PyBullet's state id and the world's
    generation of bodies when it was taken (restorable only in the same generation: the same bodies)."""

    state_id: int
    generation: int


class Simulator:
    """A PyBullet world with a flat table whose top is at ``z = 0``.

    :param mode: ``"direct"`` (headless, default) or ``"gui"`` (a window; ``RuntimeError`` at once
        where no display can be had, see :func:`display_problem`).
    :param time_step: physics step, seconds.
    :param solver_iterations: constraint solver iterations per step.
    """

    TABLE_NAME = "table"

    def __init__(self, mode: str = "direct", time_step: float = 1.0 / 240.0, solver_iterations: int = 20) -> None:
        if mode not in CONNECTION_MODES:
            raise ValueError(f"unknown simulator mode {mode!r}; allowed: {', '.join(CONNECTION_MODES)}")
        if mode == "gui" and (problem := display_problem()) is not None:
            raise RuntimeError(f"PyBullet's GUI needs a display: {problem}; use mode 'direct'")
        if not (time_step > 0):
            raise ValueError(f"time_step must be > 0 seconds, got {time_step!r}")
        self.mode = mode
        self.time_step = time_step
        self.solver_iterations_per_step = solver_iterations
        with quiet_output():  # connecting prints "argv[0]="
            self.client = bullet_client.BulletClient(connection_mode=CONNECTION_MODES[mode])
        if mode == "gui":
            self.client.configureDebugVisualizer(self.client.COV_ENABLE_GUI, 0)
        self._bodies: dict[str, int] = {}
        self._objects: set[str] = set()
        self._closed = False
        self._watcher: Callable[[], None] | None = None
        self._watch_every = self._watched_steps = 1
        self._before_step: list[Callable[[], None]] = []
        self._generation = 0  # changes whenever a body enters or leaves the world: saved states then no longer fit it
        self._saved: set[int] = set()
        self._configure()

    def _configure(self) -> None:
        self.client.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.client.setGravity(0.0, 0.0, -9.81)
        self.substeps = self._stepping_substeps = 1
        self.client.setTimeStep(self.time_step)
        self.client.setPhysicsEngineParameter(numSolverIterations=self.solver_iterations_per_step,
                                           deterministicOverlappingPairs=1)
        self._add_table()

    def reset(self) -> None:
        """Empty the world and rebuild the table, as if new: the same commands then give the same
        results bit for bit. Bodies added before (the robot too) are gone and must be added again."""
        for state_id in self._saved:
            self.client.removeState(state_id)
        self._saved.clear()
        self._generation += 1
        self.client.resetSimulation()
        self._before_step.clear()
        self._bodies.clear()
        self._objects.clear()
        self._configure()

    # -- saved states -----------------------------------------------------------------------------
    def save_state(self) -> SavedState:
        """PyBullet's in-memory copy of the world now (every body's pose and velocity, the contacts),
        restorable until a body enters or leaves the world (:meth:`add_body`, :meth:`add_visual_quad`,
        :meth:`remove_body`, :meth:`reset`)."""
        state_id = self.client.saveState()
        self._saved.add(state_id)
        return SavedState(state_id, self._generation)

    def restore_state(self, saved: SavedState) -> None:
        """Put the world back as :meth:`save_state` found it; ``ValueError`` where bodies have entered
        or left since (PyBullet can restore only the same bodies) or the state was discarded."""
        if saved.generation != self._generation or saved.state_id not in self._saved:
            raise ValueError(f"saved state {saved.state_id} no longer fits this world: bodies have entered or left "
                             "it since, or it was discarded; replay the episode instead")
        self.client.restoreState(stateId=saved.state_id)

    def discard_state(self, saved: SavedState) -> None:
        """Free a saved state's memory (one already freed, or freed by a reset, is ignored)."""
        if saved.state_id in self._saved:
            self._saved.discard(saved.state_id)
            self.client.removeState(saved.state_id)

    # -- bodies ---------------------------------------------------------------------------------
    def _add_table(self) -> None:
        half = (1.0, 1.0, 0.025)
        collision = self.client.createCollisionShape(self.client.GEOM_BOX, halfExtents=half)
        visual = self.client.createVisualShape(self.client.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_COLOR)
        table = self.client.createMultiBody(0, collision, visual, basePosition=(0.5, 0.0, -half[2]))
        self.client.changeDynamics(table, -1, lateralFriction=0.6)
        self.add_body(self.TABLE_NAME, table)

    def add_body(self, name: str, body_id: int, is_object: bool = False) -> None:
        """Register a PyBullet body under a unique ``name``; ``is_object`` marks scene objects."""
        if name in self._bodies:
            raise ValueError(f"a body named {name!r} already exists in this simulator")
        self._bodies[name] = body_id
        self._generation += 1
        if is_object:
            self._objects.add(name)

    def body(self, name: str) -> int:
        """The PyBullet id of the body called ``name``."""
        try:
            return self._bodies[name]
        except KeyError:
            raise ValueError(f"no body named {name!r}; bodies: {', '.join(self._bodies)}") from None

    def has_body(self, name: str) -> bool:
        return name in self._bodies

    @property
    def body_names(self) -> list[str]:
        return list(self._bodies)

    @property
    def object_names(self) -> list[str]:
        """Names of the scene objects (bodies added with ``is_object=True``), in insertion order."""
        return [name for name in self._bodies if name in self._objects]

    def remove_body(self, name: str) -> None:
        """Remove the body called ``name`` from the world."""
        self.client.removeBody(self.body(name))
        self._generation += 1
        del self._bodies[name]
        self._objects.discard(name)
        self.wake_objects()  # what rested on it must fall: nothing touches a sleeping body to wake it

    def wake_objects(self) -> None:
        """Wake every sleeping scene object (after a change no contact reports, such as a removal)."""
        for name in self._objects:
            self.client.changeDynamics(self._bodies[name], -1, activationState=self.client.ACTIVATION_STATE_WAKE_UP)

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World ``(position (3,), quaternion xyzw (4,))`` of a body's base."""
        position, orientation = self.client.getBasePositionAndOrientation(self.body(name))
        return np.array(position), np.array(orientation)

    def aabb(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned bounding box ``(min (3,), max (3,))`` of a body (all its links)."""
        body = self.body(name)
        lows, highs = [], []
        for link in range(-1, self.client.getNumJoints(body)):
            low, high = self.client.getAABB(body, link)
            lows.append(low)
            highs.append(high)
        return np.min(lows, axis=0), np.max(highs, axis=0)

    def set_pose(self, name: str, position: Sequence[float], orientation: Sequence[float]) -> None:
        """Put a body's base at world ``position`` (metres) with quaternion ``orientation`` (xyzw)."""
        self.client.resetBasePositionAndOrientation(self.body(name), list(position), list(orientation))

    def yaw_quaternion(self, yaw: float) -> np.ndarray:
        """Quaternion (xyzw, shape (4,)) of a turn of ``yaw`` radians about world z."""
        return np.array(self.client.getQuaternionFromEuler([0.0, 0.0, yaw]))

    def highest_hit(self, starts: Sequence[Sequence[float]], ends: Sequence[Sequence[float]], ignore: int,
                    floor: float = 0.0) -> float:
        """Highest z (metres) where the rays ``starts[k] -> ends[k]`` first hit a body other than
        ``ignore``; ``floor`` where none does."""
        top = floor
        for hit in self.client.rayTestBatch(list(starts), list(ends)):
            if hit[0] >= 0 and hit[0] != ignore:
                top = max(top, hit[3][2])
        return top

    def object_below(self, x: float, y: float, top: float, bottom: float, max_bodies: int = 4) -> str | None:
        """Name of the first scene object that a vertical ray at ``(x, y)`` meets going down from
        ``top`` to ``bottom`` (metres), through at most ``max_bodies`` other bodies (the arm); None
        where it meets the table or nothing first."""
        names = {body: name for name, body in self._bodies.items()}
        z = top
        for _ in range(max_bodies):
            body, _, _, position, _ = self.client.rayTest([x, y, z], [x, y, bottom])[0]
            name = names.get(body)
            if name in self._objects:
                return name
            if body < 0 or name == self.TABLE_NAME:
                return None
            z = position[2] - 1e-4  # on through the other body
        return None

    # -- visuals --------------------------------------------------------------------------------
    def add_visual_quad(self, corners: Sequence[Sequence[float]], rgba: Sequence[float]) -> int:
        """A visual-only flat quad (no collision, no mass) with world corners in counter-clockwise
        order seen from above; its body id."""
        client = self.client
        visual = client.createVisualShape(client.GEOM_MESH, vertices=[list(c) for c in corners], indices=[0, 1, 2, 0, 2, 3],
                                          normals=[[0.0, 0.0, 1.0]] * 4, rgbaColor=list(rgba))
        self._generation += 1
        return client.createMultiBody(0, -1, visual)

    def set_color(self, body: int, rgba: Sequence[float]) -> None:
        """Recolour a body's base visual (alpha 0 hides it from every camera)."""
        self.client.changeVisualShape(body, -1, rgbaColor=list(rgba))

    # -- stepping -------------------------------------------------------------------------------
    def before_every_step(self, hook: Callable[[], None]) -> None:
        """Call ``hook()`` before every physics step, sub-steps included, until :meth:`reset`
        (PyBullet clears joint forces after each step: a force that lasts is applied again each time)."""
        self._before_step.append(hook)

    def set_substeps(self, substeps: int) -> None:
        """Split every step of ``time_step`` from the next one on into ``substeps`` equal PyBullet
        steps (1: none; a hook that calls this mid-step changes nothing before the step is over).

        A step still counts as one in every step budget and watcher; what changes is how finely
        physics resolves it, and that the hooks run before each sub-step.
        """
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
        self.substeps = substeps

    def step(self, steps: int = 1) -> None:
        """Advance physics by ``steps`` fixed time steps (calling the watcher where one is set)."""
        for _ in range(steps):
            if self._stepping_substeps != self.substeps:
                self._stepping_substeps = self.substeps
                self.client.setTimeStep(self.time_step / self.substeps)
            for _ in range(self._stepping_substeps):
                for hook in self._before_step:
                    hook()
                self.client.stepSimulation()
            if self._watcher is not None:
                self._watched_steps += 1
                if self._watched_steps % self._watch_every == 0:
                    self._watcher()

    @contextlib.contextmanager
    def watching(self, watcher: Callable[[], None], every: int) -> Iterator[None]:
        """Call ``watcher()`` after every ``every`` physics steps inside the block (a video's frames)."""
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"every must be a positive number of physics steps, got {every!r}")
        self._watcher, self._watch_every, self._watched_steps = watcher, every, 0
        try:
            yield
        finally:
            self._watcher = None

    @contextlib.contextmanager
    def solver_iterations(self, iterations: int) -> Iterator[None]:
        """Solve constraints with ``iterations`` per step inside the block (contacts that need it)."""
        self.client.setPhysicsEngineParameter(numSolverIterations=iterations)
        try:
            yield
        finally:
            self.client.setPhysicsEngineParameter(numSolverIterations=self.solver_iterations_per_step)

    def is_at_rest(self, names: list[str], linear_tol: float = 0.005, angular_tol: float = 0.05) -> bool:
        """Whether every named body moves slower than the tolerances (m/s, rad/s)."""
        for name in names:
            linear, angular = self.client.getBaseVelocity(self.body(name))
            if np.linalg.norm(linear) > linear_tol or np.linalg.norm(angular) > angular_tol:
                return False
        return True

    def settle(
        self,
        names: list[str] | None = None,
        max_steps: int = 480,
        check_every: int = 6,
        linear_tol: float = 0.005,
        angular_tol: float = 0.05,
    ) -> SettleResult:
        """Step until the named bodies (default: the scene objects) are at rest at two checks in a
        row, ``check_every`` steps apart, or ``max_steps``; scene objects that came to rest are put to sleep.

        Sleep (Bullet's own, which it would reach after 2 s still) spares the engine bodies nothing
        touches: a resting object costs most of a physics step. Any contact with an awake body wakes
        it, and so does :meth:`remove_body`, for what rested on the removed body.
        :return: the number of steps taken and whether the bodies came to rest.
        """
        if names is None:
            names = self.object_names
        steps, checks_at_rest = 0, 0
        while steps < max_steps and checks_at_rest < 2:
            chunk = min(check_every, max_steps - steps)
            self.step(chunk)
            steps += chunk
            checks_at_rest = checks_at_rest + 1 if self.is_at_rest(names, linear_tol, angular_tol) else 0
        at_rest = checks_at_rest >= 2 or self.is_at_rest(names, linear_tol, angular_tol)
        if at_rest:
            for name in names:
                if name in self._objects:  # never the robot: its motors must keep acting
                    self.client.changeDynamics(self.body(name), -1, activationState=self.client.ACTIVATION_STATE_SLEEP)
        return SettleResult(steps=steps, at_rest=at_rest)

    # -- lifetime -------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the PyBullet client; safe to call twice."""
        if not self._closed:
            self.client.disconnect()
            self._closed = True

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
