"""A twin to rehearse on: franky-sim's FR3 holding a task's mechanism, on a loopback address.

franky-sim (``pip install franky-sim``) simulates an FR3 in MuJoCo and answers libfranka's own
UDP/TCP protocol, so :mod:`torchdoor.backends.franka` drives it exactly as it drives a real arm.
:func:`build_twin` puts the task's mechanism into the sim's scene from the same task file every
backend reads (:func:`torchdoor.backends.mujoco.scene.build_spec` compiles it; its mechanism
bodies are copied into franky-sim's MJCF tree), the arm at the task's grasp configuration and
the grasp as a weld from the hand to the grip body (a firm grasp: franky-sim's fingers are a
soft PD that a 20-40 N pull prises open). torchdoor's latch and spring rules run before every
sim step (:class:`~torchdoor.backends.mujoco.rules.MechanismRules`, the MuJoCo backend's), and
the mechanism's state is written after every step to a small file (:class:`TwinState`): for a
test's assertion only, never for the learner, which measures progress by the arm alone.

:class:`Twin` starts ``python -m torchdoor.twin`` as a child process on its own loopback address
(so twins run side by side) and stops it; :func:`serve` is what that process runs.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from torchdoor.backends.franka.arm import ArmError
from torchdoor.interface import PhysicsSettings
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.tasks.schema import TaskSpec

ROBOT_PREFIX = "robot0_"
"""franky-sim's prefix of the first robot's names."""
HAND_BODY = "hand"
"""The FR3 body the grasp is welded to (the tool point is rigid with it)."""
TWIN_DT = 0.001
"""franky-sim's step (s): one libfranka tick."""

_STATE_FIELDS = ("time", "opening", "handle", "latched", "steps", "ready")


class TwinState:
    """The twin's mechanism state in a small shared file, written by the twin after every step.

    Fields (float64): ``time`` (s of sim time), ``opening``, ``handle`` (rad or m), ``latched``
    (0/1), ``steps``, ``ready`` (1 once the sim serves). Read with :meth:`read`.
    """

    def __init__(self, path: Path, create: bool = False) -> None:
        self.path = Path(path)
        mode = "w+" if create else "r+"
        self._a = np.memmap(self.path, dtype=np.float64, mode=mode, shape=(len(_STATE_FIELDS),))
        if create:
            self._a[:] = 0.0
            self._a[1:3] = np.nan

    def write(self, **values: float) -> None:
        for k, v in values.items():
            self._a[_STATE_FIELDS.index(k)] = v

    def read(self) -> dict[str, float]:
        """A copy of the fields by name."""
        a = np.array(self._a)
        return {k: float(a[i]) for i, k in enumerate(_STATE_FIELDS)}


@dataclass(frozen=True)
class TwinScene:
    """What :func:`build_twin` made: the sim, the mechanism's names, the grasp configuration."""

    sim: Any
    q_grasp: np.ndarray
    opening_joint: str
    handle_joint: str
    grip_body: str
    grasp: str


def mechanism_mjcf(task: TaskSpec, robot: RobotSpec, physics: PhysicsSettings) -> ET.Element:
    """The task's mechanism as an MJCF ``<body>`` tree (its frame body and everything under it),
    placed in the arm's base frame, as the MuJoCo backend compiles it."""
    from torchdoor.backends.mujoco.scene import MECHANISM_PREFIX, build_spec

    spec, _ = build_spec(task, robot, physics, TWIN_DT)
    spec.compile()
    root = ET.fromstring(spec.to_xml())
    for body in root.iter("body"):
        if body.get("name") == MECHANISM_PREFIX + "frame":
            return body
    raise RuntimeError("the compiled scene has no mechanism frame")  # build_spec always adds it


def build_twin(task: TaskSpec, robot: RobotSpec | None = None) -> TwinScene:
    """franky-sim's MuJoCo simulator with one FR3 at the task's grasp configuration and the
    task's mechanism welded to its hand (not started: :class:`franky_sim.SimulationServer`
    starts it). ``robot``: the FR3's robot file (its kinematics must be franky-sim's)."""
    from franky_sim.mujoco_simulator import MujocoSimulator

    from torchdoor.backends.mujoco.scene import GRASP, MECHANISM_PREFIX, WELD_SOLREF
    from torchdoor.backends.mujoco.world import grasp_and_limits

    robot = robot or load_robot("fr3")
    if robot.name != "fr3":
        raise ValueError(f"franky-sim simulates the FR3 only, not the {robot.name}")
    physics = PhysicsSettings()
    q_grasp, _ = grasp_and_limits(task, robot, physics, 0.002)
    sim = MujocoSimulator()
    sim.add_robot(initial_q=tuple(float(v) for v in q_grasp))
    sim.worldbody.append(mechanism_mjcf(task, robot, physics))
    parts = ["opening", "handle"] if task.order != "handle_first" else ["handle", "opening"]
    grip_body = f"{MECHANISM_PREFIX}{parts[1]}_body"
    equality = sim.scene.find("equality")
    assert equality is not None  # franky-sim's scene always has one
    ET.SubElement(
        equality,
        "weld",
        name=GRASP,
        body1=ROBOT_PREFIX + HAND_BODY,
        body2=grip_body,
        solref=" ".join(str(v) for v in WELD_SOLREF),
        active="false",
    )
    return TwinScene(
        sim=sim,
        q_grasp=np.asarray(q_grasp, dtype=float),
        opening_joint=MECHANISM_PREFIX + "opening_joint",
        handle_joint=MECHANISM_PREFIX + "handle_joint",
        grip_body=grip_body,
        grasp=GRASP,
    )


def grasp_in_sim(scene: TwinScene, task: TaskSpec) -> None:
    """Once the sim has started: the mechanism closed, the weld's relative pose set where the
    hand holds the grip now, the weld on (franky-sim compiles the scene in its ``start``)."""
    import mujoco

    from torchdoor.backends.mujoco.world import grasp_weld_data

    m, d = scene.sim.model, scene.sim.data
    for name in (scene.opening_joint, scene.handle_joint):
        j = m.joint(name)
        d.qpos[m.jnt_qposadr[j.id]] = 0.0
        d.qvel[m.jnt_dofadr[j.id]] = 0.0
    mujoco.mj_forward(m, d)
    weld = m.equality(scene.grasp).id
    tool, grip = m.body(ROBOT_PREFIX + HAND_BODY).id, m.body(scene.grip_body).id
    m.eq_data[weld, :11] = grasp_weld_data(d, tool, grip, np.asarray(task.grasp.grip, dtype=float))
    d.eq_active[weld] = 1
    mujoco.mj_forward(m, d)


def serve(
    task: TaskSpec,
    host: str,
    state_file: Path | None = None,
    realtime: float = 1.0,
    duration: float | None = None,
    robot: RobotSpec | None = None,
) -> None:
    """Run the twin of ``task`` on ``host`` until SIGTERM / SIGINT (or ``duration`` s of wall
    time): franky-sim's server, torchdoor's latch and springs before each step, the mechanism's
    state to ``state_file`` after each (:class:`TwinState`). ``realtime``: 1 paces the sim at
    most at real time (franky-sim's own pacing), 0 runs it as fast as it goes."""
    import franky_sim

    from torchdoor.backends.mujoco.rules import MechanismRules

    scene = build_twin(task, robot)
    state = TwinState(state_file, create=True) if state_file is not None else None
    stop = {"now": False}

    def _stop(*_: Any) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    with scene.sim, franky_sim.SimulationServer(scene.sim, hostname_candidates=[host]) as server:
        grasp_in_sim(scene, task)
        m, d = scene.sim.model, scene.sim.data
        rules = MechanismRules(
            m, task, m.joint(scene.opening_joint).id, m.joint(scene.handle_joint).id
        )
        rules.set_latch(m, True, 0.0)  # the mechanism starts closed and latched
        scene.sim.register_pre_step_callback(lambda _sim: rules.apply(m, d))
        if state is not None:
            o, h = rules.opening_q, rules.handle_q
            counter = {"steps": 0}

            def _record(_sim: Any) -> None:
                counter["steps"] += 1
                state.write(
                    time=float(d.time),
                    opening=float(d.qpos[o]),
                    handle=float(d.qpos[h]),
                    latched=float(rules.latched),
                    steps=float(counter["steps"]),
                )

            scene.sim.register_post_step_callback(_record)
            state.write(opening=0.0, handle=0.0, latched=1.0, ready=1.0)
        print(
            f"twin ready: {task.name} on the FR3 at {host} (connect with --backend franka "
            f"--host {host}); stop it with Ctrl-C",
            flush=True,
        )
        t_end = None if duration is None else time.monotonic() + duration
        while not stop["now"] and (t_end is None or time.monotonic() < t_end):
            server.run_once(realtime=realtime if realtime > 0 else False)


def free_loopback(first: int = 100) -> str:
    """A loopback address (127.0.0.x) whose libfranka ports (1337 TCP, 1338) nothing holds."""
    import random
    import socket

    candidates = list(range(first, 255))
    random.Random(os.getpid()).shuffle(candidates)
    for x in candidates:
        host = f"127.0.0.{x}"
        try:
            with (
                socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s1,
                socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s2,
            ):
                s1.bind((host, 1337))
                s2.bind((host, 1338))
            return host
        except OSError:
            continue
    raise TwinError("no free loopback address for a twin")


class TwinError(ArmError):
    """The twin did not start, or died."""


class Twin:
    """A twin of ``task`` in a child process on ``host`` (a loopback address of its own), for a
    test or a rehearsal: ``with Twin(task, "127.0.0.42") as twin: ... twin.state()``.

    Args:
        task: a task name or file. host: the loopback address it serves on.
        folder: where its state file and log go (a temporary folder by default).
        ready_timeout: s to wait for it to serve.
    """

    def __init__(
        self,
        task: str | Path,
        host: str,
        folder: Path | None = None,
        ready_timeout: float = 60.0,
        realtime: float = 1.0,
    ) -> None:
        import tempfile

        self.task, self.host, self.ready_timeout, self.realtime = (
            task,
            host,
            ready_timeout,
            realtime,
        )
        self._tmp = None if folder is not None else tempfile.TemporaryDirectory(prefix="twin-")
        self.folder = Path(folder) if folder is not None else Path(self._tmp.name)  # type: ignore[union-attr]
        self.folder.mkdir(parents=True, exist_ok=True)
        self.state_file = self.folder / f"twin-{host}.state"
        self.log_file = self.folder / f"twin-{host}.log"
        self.proc: subprocess.Popen[bytes] | None = None
        self._state: TwinState | None = None

    def start(self) -> Twin:
        self.state_file.unlink(missing_ok=True)  # a state file of an earlier twin is not ours
        cmd = [
            sys.executable,
            "-m",
            "torchdoor.twin",
            "--task",
            str(self.task),
            "--host",
            self.host,
            "--state",
            str(self.state_file),
            "--realtime",
            str(self.realtime),
        ]
        with self.log_file.open("wb") as log:
            self.proc = subprocess.Popen(
                cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
        t0 = time.monotonic()
        while time.monotonic() - t0 < self.ready_timeout:
            if self.proc.poll() is not None:
                raise TwinError(f"the twin exited ({self.proc.returncode}): {self.log_tail()}")
            if self.state_file.is_file() and self.state_file.stat().st_size > 0:
                with contextlib.suppress(ValueError):
                    self._state = self._state or TwinState(self.state_file)
                    if self._state.read()["ready"] == 1.0:
                        return self
            time.sleep(0.1)
        tail = self.log_tail()
        self.stop()
        raise TwinError(f"the twin did not serve within {self.ready_timeout:g} s: {tail}")

    def log_tail(self, n: int = 600) -> str:
        with contextlib.suppress(OSError):
            return self.log_file.read_text(errors="replace")[-n:].strip()
        return ""

    def state(self) -> dict[str, float]:
        """The mechanism's state now (:class:`TwinState`): for assertions, not for learning."""
        if self._state is None:
            raise TwinError("the twin is not running")
        return self._state.read()

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def kill(self) -> None:
        """End the twin at once (SIGKILL), as a crashed sim ends."""
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> Twin:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


__all__ = [
    "Twin",
    "TwinError",
    "TwinScene",
    "TwinState",
    "build_twin",
    "free_loopback",
    "mechanism_mjcf",
    "serve",
]
