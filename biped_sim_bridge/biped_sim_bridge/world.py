"""The simulated robot: a pure PyBullet world (no rclpy) that the ``sim_bridge`` node wraps.

Learning code and single-process runners step it directly at full speed. Time only moves through
:meth:`BipedWorld.step`; :meth:`BipedWorld.reset` puts the robot back in its start pose while the
simulation time keeps increasing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from biped_msgs_py.convert import ClampReport, JointVector, clamp_to_limits
from biped_msgs_py.resources import share_path
from biped_msgs_py.robots import RobotSpec, get_robot
from biped_sim_bridge.actuators import AX12Servos, BeltDrive, X8ProMotors

__all__ = ["DEFAULT_PHYSICS_RATE", "DEFAULT_PUBLISH_RATE", "BipedWorld", "WorldState"]

DEFAULT_PHYSICS_RATE = {"bioloid": 240, "agh": 1000}
"""Physics rates (Hz) at which each model is stable: the Bioloid stands and walks stably at 240 Hz with the
default solver; the AGH belt knee and the 1 kHz joint controllers of the thesis need 1 kHz."""

DEFAULT_PUBLISH_RATE = {"bioloid": 120, "agh": 100}
"""Default state publish rates (Hz), divisors of the physics rates."""

HANG_HEIGHT = {"bioloid": 0.15, "agh": 0.25}
"""How far above the ground ``fixed_base`` hangs the feet, in m."""


@dataclass(frozen=True)
class WorldState:
    """A snapshot of the simulated robot; SI units, world frame = ``odom``.

    Joint arrays are in the robot's canonical order. For the AGH knee, ``position``/``velocity`` are
    the motor side of the belt (what the encoder reads), ``effort`` the motor torque.
    ``base_linear_velocity`` and ``base_angular_velocity`` are in ``base_link`` (REP-105 twist);
    ``imu_linear_acceleration`` is the specific force in ``base_link`` (+9.81 m/s^2 up at rest),
    averaged since the previous snapshot.
    """

    time: float
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    base_position: np.ndarray
    base_orientation: np.ndarray  # quaternion x, y, z, w
    base_linear_velocity: np.ndarray
    base_angular_velocity: np.ndarray
    imu_linear_acceleration: np.ndarray
    rpy: np.ndarray
    contact_force: dict[str, np.ndarray]
    standing_height: float
    fallen: bool
    held: bool


class BipedWorld:
    """PyBullet world of one robot standing on a plane, DIRECT mode (no display).

    Parameters
    ----------
    robot
        ``bioloid`` or ``agh``.
    physics_rate
        Physics steps per second in Hz (default: :data:`DEFAULT_PHYSICS_RATE`).
    seed
        Seed of the perturbations (initial pose, friction, actuator offsets and noise): the same seed
        and commands give the same trajectory.
    ground_friction
        Nominal Coulomb friction coefficient between feet and ground.
    fixed_base
        Hang the robot in the air by its base (identification rig).
    solver_iterations
        PyBullet constraint solver iterations per step (30: standing and squatting match 50 to a
        millimetre at 25 % more speed; feet use friction anchors so they do not creep).
    """

    MAX_PUSHES = 64
    MAX_PUSH_AHEAD = 60.0  # s

    def __init__(self, *, robot: str = "bioloid", physics_rate: float | None = None, seed: int = 0,
                 ground_friction: float = 1.0, fixed_base: bool = False, solver_iterations: int = 30) -> None:
        self.spec: RobotSpec = get_robot(robot)
        self.physics_rate = float(physics_rate or DEFAULT_PHYSICS_RATE[robot])
        self.dt = 1.0 / self.physics_rate
        self.ground_friction = ground_friction
        self.fixed_base = fixed_base
        self.rng = np.random.default_rng(seed)
        self.urdf_path = share_path("biped_sim_bridge", "urdf", self.spec.urdf)
        self.urdf_text = self.urdf_path.read_text()
        self.time = 0.0
        self.steps = 0

        self.pb = BulletClient(connection_mode=p.DIRECT)
        self.pb.setGravity(0, 0, -9.81)
        self.pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=solver_iterations)
        self.plane = self.pb.createMultiBody(0, self.pb.createCollisionShape(p.GEOM_PLANE))
        planar = self.spec.name == "agh"
        self.body = self.pb.loadURDF(str(self.urdf_path), useFixedBase=planar,
                                     flags=p.URDF_USE_INERTIA_FROM_FILE)
        joints = {}
        links = {}
        for i in range(self.pb.getNumJoints(self.body)):
            info = self.pb.getJointInfo(self.body, i)
            joints[info[1].decode()] = i
            links[info[12].decode()] = i
        self.joint_ids = np.array([joints[n] for n in self.spec.joint_names])
        self.foot_links = {"left": links["l_foot"], "right": links["r_foot"]}
        self.base_link = links.get("base_link", -1)
        self.rail_ids = [joints[n] for n in ("rail_x", "rail_z", "torso_pitch")] if planar else []
        self.knee = np.array([self.spec.index[n] for n in ("l_knee", "r_knee")]) if planar else np.zeros(0, int)
        self.com_offset = np.array(self.pb.getDynamicsInfo(self.body, -1)[3])
        self._nominal_mass = {i: (info[0], info[2]) for i in range(-1, self.pb.getNumJoints(self.body))
                              if (info := self.pb.getDynamicsInfo(self.body, i))[0] > 0.0}
        all_ids = list(range(self.pb.getNumJoints(self.body)))
        self.pb.setJointMotorControlArray(self.body, all_ids, p.VELOCITY_CONTROL, forces=[0.0] * len(all_ids))
        n = len(self.joint_ids)
        if planar:
            self.motors = X8ProMotors(n=n, torque_limit=float(self.spec.effort_limit.max()))
            self.belt = BeltDrive()
        else:
            self.servos = AX12Servos(n=n, stall_torque=float(self.spec.effort_limit.max()),
                                     no_load_speed=float(self.spec.velocity_limit.max()))
        self._hang_constraint: int | None = None
        self.effort = np.zeros(n)
        self.reset()

    # --- set-up -------------------------------------------------------------------------------
    def reset(self, *, start_pose: Mapping[str, float] | None = None, pose_noise: float = 0.0,
              seed: int | None = None) -> None:
        """Put the robot back in its (seeded, slightly perturbed) start pose, held until a command.

        ``start_pose`` (joint angles in rad by name, every joint) replaces the robot's own start pose, perturbed
        by ``pose_noise`` rad (standard deviation); its draws come after the default ones, so the generator's
        sequence is the same whichever pose is asked for. The feet end up 1 mm above the ground.

        Each reset draws the next perturbation (start pose, friction, actuator spread) from the world's
        generator, so the k-th trial on a world differs from the first. ``seed`` restarts the generator first:
        the robot starts exactly as on a new world with that seed, whatever ran before (trials that must be
        compared, such as a bisection over push sizes, each start the same).
        """
        pb = self.pb
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._forget_contacts()
        start = self.spec.start_vector()
        q0 = np.clip(start + self.rng.normal(0.0, 0.005, start.size), self.spec.lower, self.spec.upper)
        friction = self.ground_friction * (1.0 + self.rng.uniform(-0.05, 0.05))
        pb.changeDynamics(self.plane, -1, lateralFriction=friction)
        for link in self.foot_links.values():
            pb.changeDynamics(self.body, link, lateralFriction=friction, frictionAnchor=1)
        self._pose_joints(q0)
        lift = HANG_HEIGHT[self.spec.name] if self.fixed_base else 0.0
        if self.rail_ids:
            for jid in self.rail_ids:
                pb.resetJointState(self.body, jid, 0.0, 0.0)
            pb.resetJointState(self.body, self.rail_ids[1], lift - self._lowest_sole(), 0.0)
            self._lock_rails(True)
        else:
            pb.resetBasePositionAndOrientation(self.body, self.com_offset + [0, 0, 1.0], [0, 0, 0, 1])
            pb.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
            drop = 1.0 - self._lowest_sole() + lift
            pb.resetBasePositionAndOrientation(self.body, self.com_offset + [0, 0, drop], [0, 0, 0, 1])
            if self.fixed_base and self._hang_constraint is None:
                self._hang_constraint = pb.createConstraint(
                    self.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                    (self.com_offset + [0, 0, drop]).tolist())
        if start_pose is not None:
            if set(start_pose) != set(self.spec.joint_names):
                raise ValueError(f"start_pose must name every joint of {self.spec.name} exactly once")
            q = np.array([start_pose[n] for n in self.spec.joint_names], dtype=float)
            q0 = np.clip(q + self.rng.normal(0.0, pose_noise, q.size), self.spec.lower, self.spec.upper)
            self._pose_joints(q0)
            if self.rail_ids:  # the lowest sole back to 1 mm above the ground
                z = pb.getJointState(self.body, self.rail_ids[1])[0]
                pb.resetJointState(self.body, self.rail_ids[1], z - self._lowest_sole() + lift, 0.0)
                self._lock_rails(True)
        self.effort[:] = 0.0
        self.pushes: list[tuple[float, float, np.ndarray]] = []
        self.held = True
        self.fallen = False
        self.standing_height = float(self._base_pose()[0][2])
        self._last_v = np.zeros(3)
        self._last_v_time = self.time
        self.refresh_contacts()

    def scale_masses(self, factor: float) -> None:
        """Every link's mass and inertia at ``factor`` times the URDF's (1: the URDF's; a payload, a build error)."""
        if not (np.isfinite(factor) and factor > 0.0):
            raise ValueError(f"mass factor must be finite and positive, got {factor}")
        for link, (mass, inertia) in self._nominal_mass.items():
            self.pb.changeDynamics(self.body, link, mass=mass * factor,
                                   localInertiaDiagonal=[float(v) * factor for v in inertia])

    def _forget_contacts(self) -> None:
        """Drop every contact PyBullet remembers: lift the robot far out of reach and collide once.

        Contact manifolds keep their points (and the impulses the solver warm-starts from) across a
        re-posing of the robot; only an update that finds no overlap at all removes them.
        """
        if self.rail_ids:
            self.pb.resetJointState(self.body, self.rail_ids[1], 100.0, 0.0)
        else:
            self.pb.resetBasePositionAndOrientation(self.body, [0.0, 0.0, 100.0], [0, 0, 0, 1])
        self.pb.performCollisionDetection()

    def _pose_joints(self, q0: np.ndarray) -> None:
        """Joints at ``q0`` (rad) at rest, the actuators holding them."""
        for jid, q in zip(self.joint_ids, q0, strict=True):
            self.pb.resetJointState(self.body, int(jid), float(q), 0.0)
        if self.rail_ids:
            self.motors.reset(q0, self.rng)
            self.belt.reset(q0[self.knee])
        else:
            self.servos.reset(q0, self.rng)

    def rail_state(self) -> tuple[float, float, float, float, float, float]:
        """Planar robots: the rails' ``x, xd, z, zd`` (m, m/s) and the torso's ``pitch, pitch_rate`` (rad, rad/s)."""
        if not self.rail_ids:
            raise ValueError(f"{self.spec.name} has no rails (not a planar robot)")
        (x, xd), (z, zd), (pitch, rate) = ((s[0], s[1]) for s in self.pb.getJointStates(self.body, self.rail_ids))
        return x, xd, z, zd, pitch, rate

    def refresh_contacts(self) -> None:
        """Recompute the contact cache for the present pose.

        PyBullet keeps the contact points of the last step across ``resetJointState``; the next step
        warm-starts from them, so without this what happened before a reset leaks into the steps after
        it and two runs from the same seed can differ.
        """
        self.pb.performCollisionDetection()

    def _lowest_sole(self) -> float:
        """Lowest z of either foot's collision box in m, less a 1 mm gap."""
        return min(self.pb.getAABB(self.body, link)[0][2] for link in self.foot_links.values()) - 0.001

    def _lock_rails(self, lock: bool) -> None:
        if lock:
            targets = [self.pb.getJointState(self.body, j)[0] for j in self.rail_ids]
            self.pb.setJointMotorControlArray(self.body, self.rail_ids, p.POSITION_CONTROL,
                                              targetPositions=targets, forces=[1e5] * 3)
        else:
            self.pb.setJointMotorControlArray(self.body, self.rail_ids, p.VELOCITY_CONTROL, forces=[0.0] * 3)

    # --- commands -----------------------------------------------------------------------------
    def apply_command(self, cmd: JointVector) -> list[ClampReport]:
        """Apply a validated command (see :func:`biped_msgs_py.convert.from_joint_trajectory`).

        Values beyond the limits are clamped; the returned reports say which. The first command
        releases the hold of the start pose. Raises ``ValueError`` for joints this robot lacks.
        """
        unknown = [n for n in cmd.names if n not in self.spec.index]
        if unknown:
            raise ValueError(f"unknown joints: {unknown}")
        cmd, reports = clamp_to_limits(cmd, self.spec)
        idx = np.array([self.spec.index[n] for n in cmd.names])
        if self.rail_ids:
            if cmd.effort is not None:
                self.motors.command_effort(idx, cmd.effort)
            else:
                q, _ = self._motor_side(*self._joint_states())
                self.motors.command_position(idx, cmd.position, cmd.velocity, q)
        else:
            if cmd.position is None:
                raise ValueError("AX-12A servos take positions, not efforts")
            self.servos.command(idx, cmd.position, cmd.velocity)
        self.release_hold()
        return reports

    def release_hold(self) -> None:
        """End the hold of the start pose (the first command does; so does a driver's, in device mode)."""
        if self.held:
            self.held = False
            if self.rail_ids and not self.fixed_base:
                self._lock_rails(False)

    def push(self, force: np.ndarray, duration: float, start: float | None = None) -> None:
        """Push ``base_link``: ``force`` (N, x y z in ``odom``) at its centre of mass for ``duration`` s.

        The force acts on every physics step that starts at or after ``start`` (sim time in s; ``None``: the next
        step) and before ``start + duration``, so the impulse is ``force * duration`` to within a step.
        Pushes add up; a reset clears them. At most :attr:`MAX_PUSHES` are pending, each starting within
        :attr:`MAX_PUSH_AHEAD` s and lasting at most as long (memory stays bounded whatever a client sends).
        Raises ``ValueError`` for non-finite values, a negative duration, or a push beyond those bounds.
        """
        force = np.asarray(force, dtype=float).reshape(3)
        t0 = self.time if start is None else float(start)
        if not (np.all(np.isfinite(force)) and math.isfinite(duration) and math.isfinite(t0)) or duration < 0.0:
            raise ValueError("a push needs a finite force, start time and a duration >= 0")
        if t0 > self.time + self.MAX_PUSH_AHEAD or duration > self.MAX_PUSH_AHEAD:
            raise ValueError(f"a push must start and end within {self.MAX_PUSH_AHEAD:g} s of now")
        if len(self.pushes) >= self.MAX_PUSHES:
            raise ValueError(f"{self.MAX_PUSHES} pushes are pending already")
        self.pushes.append((t0, t0 + duration, force))

    def _apply_pushes(self) -> None:
        t = self.time + 1e-9
        self.pushes = [p_ for p_ in self.pushes if p_[1] > t]
        total = sum((f for t0, t1, f in self.pushes if t0 <= t), np.zeros(3))
        if np.any(total):
            pos = self.pb.getBasePositionAndOrientation(self.body)[0]
            self.pb.applyExternalForce(self.body, -1, total.tolist(), list(pos), p.WORLD_FRAME)

    # --- stepping -----------------------------------------------------------------------------
    def _joint_states(self) -> tuple[np.ndarray, np.ndarray]:
        js = self.pb.getJointStates(self.body, self.joint_ids)
        if not self.rail_ids:  # servo torque as applied by the velocity motors in the last step
            self.effort = np.array([s[3] for s in js])
        return np.array([s[0] for s in js]), np.array([s[1] for s in js])

    def _motor_side(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.knee.size:
            q, qd = q.copy(), qd.copy()
            q[self.knee], qd[self.knee] = self.belt.theta, self.belt.omega
        return q, qd

    def step(self, n: int = 1) -> None:
        """Advance the simulation by ``n`` physics steps of ``dt`` s.

        While the robot is held (after :meth:`reset`, until the first command) only time advances: the
        robot stays exactly in its start pose, so the first command finds the state :meth:`reset` made,
        however long the hold lasted, and the generator draws nothing meanwhile.
        """
        if self.held:
            self.steps += n
            self.time = self.steps * self.dt
            return
        pb = self.pb
        for _ in range(n):
            q, qd = self._joint_states()
            if self.rail_ids:
                qm, qdm = self._motor_side(q, qd)
                tau_m = self.motors.step(qm, qdm, self.dt)
                tau = tau_m.copy()
                tau[self.knee] = self.belt.step(tau_m[self.knee], q[self.knee], qd[self.knee], self.dt)
                pb.setJointMotorControlArray(self.body, self.joint_ids, p.TORQUE_CONTROL, forces=tau)
                self.effort = tau_m
            else:
                v, f = self.servos.step(q, qd)
                pb.setJointMotorControlArray(self.body, self.joint_ids, p.VELOCITY_CONTROL,
                                             targetVelocities=v, forces=f)
            if self.pushes:
                self._apply_pushes()
            pb.stepSimulation()
            self.steps += 1
            self.time = self.steps * self.dt

    # --- state --------------------------------------------------------------------------------
    def _base_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Base link frame position, orientation (xyzw) and world-frame linear/angular velocity."""
        if self.rail_ids:
            s = self.pb.getLinkState(self.body, self.base_link, computeLinkVelocity=1, computeForwardKinematics=1)
            # the link velocity PyBullet reports is its centre of mass's; base_link's origin moves with
            # v_com - w x (p_com - p_origin)
            w, r = np.array(s[7]), np.array(s[0]) - np.array(s[4])
            return np.array(s[4]), np.array(s[5]), np.array(s[6]) - np.cross(w, r), w
        pos, orn = self.pb.getBasePositionAndOrientation(self.body)
        lin, ang = self.pb.getBaseVelocity(self.body)
        rot = np.array(self.pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        # PyBullet reports the base's centre of mass; base_link is offset from it
        r = rot @ self.com_offset
        w = ang
        lin = (lin[0] - (w[1] * r[2] - w[2] * r[1]), lin[1] - (w[2] * r[0] - w[0] * r[2]),
               lin[2] - (w[0] * r[1] - w[1] * r[0]))
        return np.array(pos) - r, np.array(orn), np.array(lin), np.array(ang)

    def contact_forces(self) -> dict[str, np.ndarray]:
        """Total ground reaction force on each foot in N, world frame."""
        out = {}
        for side, link in self.foot_links.items():
            f = np.zeros(3)
            for c in self.pb.getContactPoints(self.body, self.plane, link):
                f += c[9] * np.array(c[7]) + c[10] * np.array(c[11]) + c[12] * np.array(c[13])
            out[side] = f
        return out

    def state(self) -> WorldState:
        """Return the current state; also updates the (sticky) fall flag."""
        q, qd = self._joint_states()
        if self.rail_ids:
            q, qd = self._motor_side(q, qd)
        pos, orn, lin, ang = self._base_pose()
        rot = np.array(self.pb.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3)
        span = self.time - self._last_v_time
        acc = (lin - self._last_v) / span if span > 0 else np.zeros(3)
        self._last_v, self._last_v_time = lin, self.time
        rpy = np.array(self.pb.getEulerFromQuaternion(orn.tolist()))
        fallen = self.spec.fall.fallen(float(pos[2]), float(rpy[0]), float(rpy[1]), self.standing_height)
        self.fallen = self.fallen or (fallen and not self.fixed_base)
        return WorldState(
            time=self.time, names=self.spec.joint_names, position=q, velocity=qd, effort=self.effort.copy(),
            base_position=pos, base_orientation=orn, base_linear_velocity=rot.T @ lin,
            base_angular_velocity=rot.T @ ang, imu_linear_acceleration=rot.T @ (acc + [0.0, 0.0, 9.81]),
            rpy=rpy, contact_force=self.contact_forces(), standing_height=self.standing_height,
            fallen=self.fallen, held=self.held)

    def joint_vector(self) -> JointVector:
        """Current joint positions, velocities and efforts as a :class:`JointVector`."""
        q, qd = self._joint_states()
        if self.rail_ids:
            q, qd = self._motor_side(q, qd)
        return JointVector(self.spec.joint_names, q, qd, self.effort.copy())

    def close(self) -> None:
        """Disconnect from PyBullet; safe to call twice."""
        if self.pb is not None:
            try:
                self.pb.disconnect()
            except p.error:
                pass
            self.pb = None

    def __enter__(self) -> BipedWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
