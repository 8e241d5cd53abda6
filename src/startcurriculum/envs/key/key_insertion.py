"""The MuJoCo 7-DoF key insertion of the paper's §5.3 (Fig. 7, Fig. 8), batched.

Settings: docs/paper-settings.md §5; our choices where they are silent: docs/settings.md §5.3.
The model is built in code with ``mujoco.MjSpec``:

- **Arm**: the 7-DoF arm of Gymnasium's Pusher, read at run time from the ``pusher_v5.xml``
  that ships inside the installed ``gymnasium`` package (:func:`pusher_xml`; nothing is copied
  into this repository). Its puck, goal marker, table and fingertip spheres are removed; its
  base moves to (0, −0.188, 0) and its joints get the key task's ranges, damping and armature
  (:data:`JOINT_LOW`, :data:`JOINT_HIGH`, :data:`DAMPING`, :data:`ARMATURE`). Zero gravity,
  timestep 0.01 with the file's Euler integrator, one simulator step per policy step.
- **Actions are joint torques**: 7 motors, control range ±1, gear 1, as in the authors'
  released model; the paper's "joint accelerations" is not what that model did, and a policy
  trained on torques faces the arm's inertia, damping and contacts as the paper's runs did.
  Actions outside ±1 are clipped.
- **Key**: a rigid body on the gripper, its frame 0.18 beyond the wrist-roll origin (the
  palm): a cylinder of radius 0.028 from −0.25 to +0.05 along the tool z axis and two bits
  (radius 0.028, 2.5 cm long, at the tip) beside it towards −y, with the three sites tip
  (0, 0, −0.25), top (0, 0, 0.05) and side (0.15, 0, −0.1).
- **Lock**: :data:`LOCK_BOXES` around the keyhole centre (0, 0.3, −0.55): two plate layers
  with a slot (the second also with a pocket towards +x in which the bits turn), a ledge under
  the second layer, a block beside the floor, and the floor. Only the key and the gripper
  collide, and only with the lock (the arm's other links, as in Pusher, collide with nothing).
- **Success**: the L2 norm of the 9-D vector (tip, top, side) − targets below 0.03; reward 1
  on that step and the episode terminates. T = 500.
- **Failure**: the key tip more than 0.4 from the keyhole centre terminates the episode
  (terminated, not a success, reward 0).
- **Observation** (23-D float32): qpos (7), qvel (7), the world positions of tip, top, side.
- **Starts** (:class:`~startcurriculum.spaces.FiniteStartSet`): joint angles with velocity 0,
  feasible states of the random walks from the goal (:mod:`startcurriculum.envs.key.key_starts`).
  A state that is not a row of the set (a start given by hand, RC's walks, SG's probes) is
  feasible when it lies within the joint ranges, its tip inside the 0.4 sphere, and the key
  and gripper penetrate the lock by at most :data:`PENETRATION_TOLERANCE` (decided in numpy
  from the shapes by :mod:`startcurriculum.envs.key.key_geometry`, by MuJoCo's contacts where
  the numpy bounds straddle the tolerance: :class:`ContactCheck`).

Batched stepping: :class:`~startcurriculum.envs.mujoco.mujoco_maze.BatchedRollout` (one
:class:`mujoco.rollout.Rollout` call per policy step for the whole batch, in C). The site
positions, success and the sphere test are computed in numpy from qpos by the arm's forward
kinematics (:func:`tool_poses`), which the tests check against MuJoCo's own.
"""

from __future__ import annotations

import importlib.resources
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from startcurriculum.envs.base import StepResult
from startcurriculum.envs.key.key_geometry import UNDECIDED, WITHIN, LockGeometry
from startcurriculum.envs.mujoco.mujoco_maze import (
    BatchedRollout,
    RowSteps,
    positive,
    require_mujoco,
)
from startcurriculum.errors import UserError
from startcurriculum.selection.probes import ProbeStore
from startcurriculum.spaces import FiniteStartSet

if TYPE_CHECKING:
    import mujoco

JOINT_NAMES = (
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
)
#: joint ranges, damping and armature of the key task (docs/paper-settings.md §5)
JOINT_LOW = np.array([-2.2854, -0.5236, -3.9, -2.3213, -3.15, -2.094, -3.15])
JOINT_HIGH = np.array([1.7146, 1.3963, 0.8, 0.0, 3.15, 0.0, 3.15])
DAMPING = np.array([10.0, 10.0, 0.1, 1.0, 0.1, 0.1, 0.1])
ARMATURE = 0.04
#: MuJoCo's joint limits are soft: an arm pushed against one overshoots it by a hair, so
#: trajectory states live within the ranges widened by this much (starts within the ranges)
LIMIT_SLACK = 0.1
CONTROL_RANGE = 1.0
TIMESTEP = 0.01
#: the arm's base (the shoulder-pan body) in the key task's world
BASE = np.array([0.0, -0.188, 0.0])
#: the key's frame (the tool frame) beyond the wrist-roll origin, along its x axis
TOOL_OFFSET = 0.18
KEY_RADIUS = 0.028
KEYHOLE_CENTRE = np.array([0.0, 0.3, -0.55])
#: site positions in the tool frame (tip, top, side) and their targets in the world frame
SITES = np.array([[0.0, 0.0, -0.25], [0.0, 0.0, 0.05], [0.15, 0.0, -0.1]])
TARGETS = np.array([[0.0, 0.3, -0.70], [0.0, 0.3, -0.40], [-0.15, 0.3, -0.55]])
SITE_NAMES = ("tip", "top", "side")
SUCCESS_DISTANCE = 0.03
KILL_RADIUS = 0.4
#: the paper's goal configuration; its 9-D distance is 0.0282
GOAL_QPOS = np.array([1.55, 0.4, -3.75, -1.15, 1.81, -2.09, 0.05])
#: how far the key or the gripper of a start may sink into the lock (soft contacts: a key
#: pressed against a plate rests a few millimetres inside it)
PENETRATION_TOLERANCE = 0.01
#: the lock's boxes (centre, half-sizes), world frame (docs/paper-settings.md §5)
LOCK_BOXES = (
    # first plate layer, z = -0.55 ± 0.025: slot x ∈ [-0.032, 0.032], y ∈ [0.274, 0.403]
    ((0.216, 0.3, -0.55), (0.183, 0.469, 0.025)),
    ((-0.216, 0.3, -0.55), (0.183, 0.469, 0.025)),
    ((0.0, 0.586, -0.55), (0.032, 0.183, 0.025)),
    ((0.0, 0.084, -0.55), (0.032, 0.19, 0.025)),
    # second layer, z = -0.62 ± 0.025: the same slot plus the pocket x ∈ [0.032, 0.113]
    ((0.256, 0.3, -0.62), (0.143, 0.469, 0.025)),
    ((-0.216, 0.3, -0.62), (0.183, 0.469, 0.025)),
    ((0.0, 0.586, -0.62), (0.032, 0.183, 0.025)),
    ((0.0, 0.084, -0.62), (0.032, 0.19, 0.025)),
    # a ledge under the second layer, the block beside the floor, the floor
    ((0.0, 0.38, -0.648), (0.183, 0.025, 0.002)),
    ((-0.216, 0.3, -0.6715), (0.183, 0.469, 0.0205)),
    ((0.0, 0.38, -0.695), (0.183, 0.15, 0.002)),
)
#: the lock's first plate layer's mid-plane: a tip below it is in the lock (the authors'
#: released code splits its start set there: its "inside" states all have the tip below it)
IN_LOCK_Z = -0.55
#: the key's cylinders in the tool frame: (centre, half-length); all of radius KEY_RADIUS
KEY_CYLINDERS = (
    ((0.0, 0.0, -0.1), 0.15),
    ((0.0, -0.028, -0.2375), 0.0125),
    ((0.0, -0.056, -0.2375), 0.0125),
)
OBS_DIM = 23


def pusher_xml() -> str:
    """The path of the Pusher model inside the installed ``gymnasium`` package."""
    try:
        assets = importlib.resources.files("gymnasium.envs.mujoco") / "assets"
    except ModuleNotFoundError as error:
        raise UserError(f"the key insertion needs gymnasium's MuJoCo assets: {error}") from None
    for name in ("pusher_v5.xml", "pusher.xml"):
        path = assets / name
        if path.is_file():
            return str(path)
    raise UserError(
        "the key insertion needs gymnasium's Pusher model (gymnasium/envs/mujoco/assets/"
        "pusher_v5.xml), which this gymnasium does not ship"
    )


def build_spec() -> mujoco.MjSpec:
    """The key task's ``mujoco.MjSpec``: Pusher's arm, the key on its gripper, the lock."""
    mujoco = require_mujoco()
    spec = mujoco.MjSpec.from_file(pusher_xml())
    spec.modelname = "key-insertion"
    for name in ("object", "goal", "tips_arm"):
        spec.delete(spec.body(name))
    spec.delete(spec.geom("table"))
    spec.option.timestep = TIMESTEP
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.body("r_shoulder_pan_link").pos = BASE.tolist()
    for joint_name, damping in zip(JOINT_NAMES, DAMPING, strict=True):
        joint = spec.joint(joint_name)
        index = JOINT_NAMES.index(joint_name)
        joint.range = [JOINT_LOW[index], JOINT_HIGH[index]]
        joint.damping = [float(damping), 0.0, 0.0]
        joint.armature = ARMATURE
    for actuator in spec.actuators:
        actuator.ctrlrange = [-CONTROL_RANGE, CONTROL_RANGE]
        actuator.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # Moving geoms collide with the lock only (contype 1, conaffinity 0; the lock 0 and 1).
    wrist = spec.body("r_wrist_roll_link")
    for geom in wrist.geoms:
        geom.contype, geom.conaffinity = 1, 0
    key = wrist.add_body(name="key", pos=[TOOL_OFFSET, 0.0, 0.0])
    brown = [0.545, 0.271, 0.075, 1.0]
    for centre, half in KEY_CYLINDERS:
        geom = key.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[KEY_RADIUS, half, 0.0],
            pos=list(centre),
            density=2000.0,
            friction=[0.5, 0.1, 0.1],
            rgba=brown,
        )
        geom.contype, geom.conaffinity = 1, 0
    for name, position in zip(SITE_NAMES, SITES, strict=True):
        key.add_site(name=name, pos=position.tolist(), size=[0.01, 0.0, 0.0])
    lock = spec.worldbody.add_body(name="lock")
    for index, (box_centre, box_half) in enumerate(LOCK_BOXES):
        geom = lock.add_geom(
            name=f"lock{index}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(box_half),
            pos=list(box_centre),
            friction=[0.5, 0.1, 0.1],
            rgba=[0.2, 0.2, 0.8, 0.6] if index < 8 else [0.2, 0.6, 0.2, 0.6],
        )
        geom.contype, geom.conaffinity = 0, 1
    for name, target in zip(SITE_NAMES, TARGETS, strict=True):
        marker = spec.worldbody.add_geom(
            name=f"target_{name}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.01, 0.0, 0.0],
            pos=target.tolist(),
            rgba=[1.0, 0.0, 0.0, 1.0],
        )
        marker.contype, marker.conaffinity = 0, 0
    return spec


def build_model() -> mujoco.MjModel:
    """The MuJoCo model of the key task."""
    return build_spec().compile()


def build_contact_model() -> mujoco.MjModel:
    """A copy of the model for penetration checks: two contact sensors (the key against the
    lock, the gripper against the lock), each the smallest contact distance, and as little
    else as MuJoCo allows."""
    mujoco = require_mujoco()
    spec = build_spec()
    fields = mujoco.mjtConDataField
    for name, body in (("key_contact", "key"), ("gripper_contact", "r_wrist_roll_link")):
        sensor = spec.add_sensor(
            name=name,
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            objname=body,
            reftype=mujoco.mjtObj.mjOBJ_BODY,
            refname="lock",
        )
        sensor.intprm[0] = (1 << int(fields.mjCONDATA_FOUND)) | (1 << int(fields.mjCONDATA_DIST))
        sensor.intprm[1] = 1  # reduce: the contact of least distance
        sensor.intprm[2] = 1
    # Collision detection runs only with the constraint pipeline on (disabling it skips
    # collisions too); one solver iteration keeps its cost small, the forces are not used.
    off = mujoco.mjtDisableBit
    spec.option.disableflags = int(
        off.mjDSBL_ACTUATION
        | off.mjDSBL_SPRING
        | off.mjDSBL_DAMPER
        | off.mjDSBL_LIMIT
        | off.mjDSBL_WARMSTART
    )
    spec.option.iterations = 1
    spec.option.ls_iterations = 1
    return spec.compile()


# -- forward kinematics in numpy ------------------------------------------------------------
def _rotations(axis: str, angles: np.ndarray) -> np.ndarray:
    return _rotation_matrices(axis, np.cos(angles), np.sin(angles))


def _rotation_matrices(axis: str, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    out = np.zeros((*c.shape, 3, 3))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    k = 3 - i - j
    out[..., k, k] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


#: the chain below the base: (joint axis, offset of the next body in this joint's frame)
_CHAIN = (
    ("z", (0.1, 0.0, 0.0)),  # shoulder pan → shoulder lift
    ("y", (0.0, 0.0, 0.0)),  # shoulder lift → upper-arm roll
    ("x", (0.4, 0.0, 0.0)),  # upper-arm roll → elbow flex
    ("y", (0.0, 0.0, 0.0)),  # elbow flex → forearm roll
    ("x", (0.321, 0.0, 0.0)),  # forearm roll → wrist flex
    ("y", (0.0, 0.0, 0.0)),  # wrist flex → wrist roll
    ("x", (TOOL_OFFSET, 0.0, 0.0)),  # wrist roll → the key's frame
)


def tool_poses(qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World position (N, 3) and rotation (N, 3, 3) of the key's frame at joint angles
    (N, 7): the product of the 7 joint rotations along Pusher's chain (every body of which
    has the world's orientation at zero angles)."""
    qpos = np.asarray(qpos, dtype=np.float64).reshape(-1, 7)
    n = qpos.shape[0]
    position = np.broadcast_to(BASE, (n, 3)).copy()
    cos, sin = np.cos(qpos), np.sin(qpos)
    rotation = None
    # The products that multiply by exact 1s and 0s are left out (the first joint's
    # rotation is the chain's, an offset along x scales one column): the same values.
    for k, (axis, offset) in enumerate(_CHAIN):
        joint = _rotation_matrices(axis, cos[:, k], sin[:, k])
        rotation = joint if rotation is None else rotation @ joint
        if offset[1] == offset[2] == 0.0:
            if offset[0] != 0.0:
                position += rotation[:, :, 0] * offset[0]
        else:
            position += rotation @ np.asarray(offset)
    assert rotation is not None  # the chain has joints
    return position, rotation


def site_positions(qpos: np.ndarray) -> np.ndarray:
    """World positions (N, 3, 3) of the sites tip, top, side at joint angles (N, 7)."""
    position, rotation = tool_poses(qpos)
    return position[:, None, :] + np.einsum("nij,sj->nsi", rotation, SITES)


def site_distance(sites: np.ndarray) -> np.ndarray:
    """The 9-D distance ‖sites − targets‖ (N,) of site positions (N, 3, 3)."""
    return np.sqrt(((sites - TARGETS) ** 2).sum(axis=(1, 2)))


def tip_in_sphere(sites: np.ndarray) -> np.ndarray:
    """True where the tip lies within the kill sphere (0.4 around the keyhole centre)."""
    offset = sites[:, 0, :] - KEYHOLE_CENTRE
    return np.einsum("ij,ij->i", offset, offset) <= KILL_RADIUS**2


class ContactCheck:
    """How deep the key and the gripper sink into the lock at many joint configurations.

    :meth:`within` decides it in numpy where it can (:class:`~startcurriculum.envs.
    key_geometry.LockGeometry`: bounds on every geom–box pair's penetration depth from the
    shapes themselves) and asks MuJoCo for the rest, the configurations whose bounds straddle
    the tolerance. :meth:`penetration` is MuJoCo's own collision detection, in C: one
    :class:`mujoco.rollout.Rollout` call of one step of :func:`build_contact_model` (whose
    sensors are computed at the state the step starts from) per batch."""

    def __init__(self) -> None:
        mujoco = require_mujoco()
        self.model = build_contact_model()
        self._data = mujoco.MjData(self.model)
        self._pool = mujoco.rollout.Rollout(nthread=0)
        self._qpos = mujoco.mj_stateSize(self.model, int(mujoco.mjtState.mjSTATE_TIME))
        self._nstate = mujoco.mj_stateSize(self.model, int(mujoco.mjtState.mjSTATE_FULLPHYSICS))
        # A geom of the key comes no nearer to the lock's boxes than this when the key's
        # frame is this far above the top plate: such configurations skip the check.
        self._reach = 0.25 + 2 * KEY_RADIUS + 0.05
        self.geometry = LockGeometry(self.model)

    def within(
        self,
        qpos: np.ndarray,
        tolerance: float = PENETRATION_TOLERANCE,
        poses: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """True where no geom of the key or the gripper sinks deeper than ``tolerance`` into
        the lock, at joint angles (N, 7) (``poses``: their :func:`tool_poses`, if at hand)."""
        qpos = np.asarray(qpos, dtype=np.float64).reshape(-1, 7)
        position, rotation = tool_poses(qpos) if poses is None else poses
        verdict = self.geometry.classify(position, rotation, tolerance)
        ok = verdict == WITHIN
        undecided = np.flatnonzero(verdict == UNDECIDED)
        if undecided.shape[0]:
            ok[undecided] = self.penetration(qpos[undecided]) <= tolerance
        return ok

    def penetration(self, qpos: np.ndarray) -> np.ndarray:
        """(N,) the deepest penetration of the key or the gripper into the lock, ≥ 0 (0 when
        nothing touches)."""
        qpos = np.asarray(qpos, dtype=np.float64).reshape(-1, 7)
        depth = np.zeros(qpos.shape[0])
        position, _ = tool_poses(qpos)
        near = position[:, 2] < -0.525 + self._reach
        if not near.any():
            return depth
        state = np.zeros((int(near.sum()), self._nstate))
        state[:, self._qpos : self._qpos + 7] = qpos[near]
        n = state.shape[0]
        sensors = np.zeros((n, 1, self.model.nsensordata))
        self._pool.rollout(
            [self.model] * n,
            [self._data],
            state,
            np.zeros((n, 1, self.model.nu)),
            nstep=1,
            skip_checks=True,
            state=np.zeros((n, 1, self._nstate)),
            sensordata=sensors,
        )
        sensors = sensors[:, 0, :].reshape(-1, 2, 2)  # (found, distance) per sensor
        distance = np.where(sensors[..., 0] > 0, sensors[..., 1], 0.0)
        depth[near] = np.maximum(-distance.min(axis=1), 0.0)
        return depth

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.close()


def feasible_configurations(
    qpos: np.ndarray, contacts: ContactCheck, tolerance: float = PENETRATION_TOLERANCE
) -> np.ndarray:
    """True where joint angles (N, 7) are a feasible start: inside the joint ranges, the tip
    inside the 0.4 sphere, no penetration of the lock deeper than ``tolerance``."""
    qpos = np.asarray(qpos, dtype=np.float64).reshape(-1, 7)
    ok = np.all((qpos >= JOINT_LOW) & (qpos <= JOINT_HIGH), axis=1) & np.isfinite(qpos).all(1)
    if not ok.any():
        return ok
    position, rotation = tool_poses(qpos[ok])
    tip = position + rotation @ SITES[0]
    inside = np.einsum("ij,ij->i", tip - KEYHOLE_CENTRE, tip - KEYHOLE_CENTRE) <= KILL_RADIUS**2
    ok[ok] = inside
    if inside.any():
        ok[ok] = contacts.within(qpos[ok], tolerance, (position[inside], rotation[inside]))
    return ok


class KeyInsertion(RowSteps):
    """A batch of key-insertion episodes, a :class:`~startcurriculum.envs.base.VectorTask`.

    Parameters
    ----------
    starts:
        The feasible starts (joint angles, n × 7), e.g. from
        :func:`~startcurriculum.envs.key.key_starts.load_starts`; their first row must be the
        goal configuration.
    initial:
        Indices of the rows the first iterations start from (states near the goal).
    horizon:
        Episode length T (paper: 500).
    threads:
        Worker threads of the rollout pool; 1 steps on the calling thread.
    evaluation_size:
        Size of the fixed evaluation subset of the starts (paper: 100).
    probe_store:
        Where the start set keeps the feasibility of SG's probes between processes
        (:class:`~startcurriculum.envs.key.key_starts.ProbeTableCache`; None: in memory only).
    """

    #: rllab, which the authors' released implementation trains with, ends every path at the
    #: horizon and bootstraps with 0 there: the time limit is part of the task
    horizon_is_terminal = True
    control_range = CONTROL_RANGE
    #: RC's walks run the arm's dynamics from their seed (joint speeds carry over)
    walk_resets_state = False

    def __init__(
        self,
        starts: np.ndarray,
        initial: np.ndarray,
        horizon: int = 500,
        threads: int = 1,
        evaluation_size: int = 100,
        probe_store: ProbeStore | None = None,
    ):
        require_mujoco()
        self.horizon = positive("horizon", horizon, int)
        self.threads = positive("threads", threads, int)
        starts = np.asarray(starts, dtype=np.float64)
        if starts.ndim != 2 or starts.shape[1] != 7 or starts.shape[0] == 0:
            raise UserError(f"key-insertion starts must be an (n, 7) array, got {starts.shape}")
        self.contacts = ContactCheck()
        self.start_space = FiniteStartSet(
            states=starts,
            initial=initial,
            goal=GOAL_QPOS,
            low=JOINT_LOW - LIMIT_SLACK,
            high=JOINT_HIGH + LIMIT_SLACK,
            feasible=self.is_feasible,
            evaluation_size=positive("evaluation_size", evaluation_size, int),
            probe_store=probe_store,
        )
        self.model = build_model()
        self._sim = BatchedRollout(self.model, 1, self.threads)
        self._qpos, self._qvel = self._sim.qpos, self._sim.qvel
        high = np.full(OBS_DIM, np.inf, dtype=np.float32)
        high[:7] = JOINT_HIGH + LIMIT_SLACK
        low = -high
        low[:7] = JOINT_LOW - LIMIT_SLACK
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(
            -CONTROL_RANGE, CONTROL_RANGE, shape=(7,), dtype=np.float32
        )

    def close(self) -> None:
        """Stop the rollout pools' threads (also done when the task is collected)."""
        self._sim.close()
        self.contacts.close()

    def demonstration(self) -> np.ndarray:
        """The insertion of paper §5.3 as states (L, 7), from out of the lock to the goal: the
        extraction path of :mod:`~startcurriculum.envs.key.key_starts` reversed, kept to its
        feasible configurations (``demo-reverse`` starts from it)."""
        from startcurriculum.envs.key.key_starts import extraction_path

        path = extraction_path()[::-1]
        return np.ascontiguousarray(path[self.is_feasible(path)])

    def start_groups(self, states: np.ndarray) -> dict[str, np.ndarray]:
        """Starts with the key's tip in the lock (below the first plate's mid-plane, z <
        :data:`IN_LOCK_Z`, the released code's split) and above it, as masks over joint
        angles (N, 7): evaluation reports the two groups' success apart, as the released
        code's does (:class:`~startcurriculum.envs.base.GroupsStarts`)."""
        tip_z = site_positions(np.asarray(states, dtype=np.float64).reshape(-1, 7))[:, 0, 2]
        in_lock = tip_z < IN_LOCK_Z
        return {"in_lock": in_lock, "above_lock": ~in_lock}

    # -- geometry -------------------------------------------------------------------------
    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        """True where joint angles (N, 7) are a feasible start (module docstring)."""
        return feasible_configurations(states, self.contacts)

    @property
    def default_start(self) -> np.ndarray | None:
        return None

    @property
    def num_envs(self) -> int:
        return self._sim.num_envs

    @property
    def _state(self) -> np.ndarray:
        return self._sim.state

    @property
    def controllable(self) -> np.ndarray:
        """s̄ of every episode: the 7 joint angles, shape (n, 7), a copy."""
        return self._state[:, self._qpos : self._qpos + 7].copy()

    def _checked(self, starts: np.ndarray) -> np.ndarray:
        starts = np.asarray(starts, dtype=np.float64)
        if starts.ndim != 2 or starts.shape[1] != 7:
            raise UserError(f"starts must be rows of 7 joint angles, got shape {starts.shape}")
        ok = self.is_feasible(starts)
        if not ok.all():
            self._explain(starts[~ok][0])
        return starts

    def _explain(self, start: np.ndarray) -> None:
        """The user-facing error for an infeasible start."""
        text = f"start {tuple(np.round(start, 4).tolist())}"
        if not np.isfinite(start).all():
            raise UserError(f"{text} is not finite")
        outside = (start < JOINT_LOW) | (start > JOINT_HIGH)
        if outside.any():
            k = int(np.argmax(outside))
            raise UserError(
                f"{text}: {JOINT_NAMES[k]} = {start[k]:.4f} lies outside its range "
                f"[{JOINT_LOW[k]}, {JOINT_HIGH[k]}]"
            )
        tip = site_positions(start[None])[0, 0]
        if not tip_in_sphere(site_positions(start[None]))[0]:
            gap = float(np.linalg.norm(tip - KEYHOLE_CENTRE))
            raise UserError(
                f"{text} puts the key tip {gap:.3f} from the keyhole centre, outside the "
                f"{KILL_RADIUS} sphere of feasible starts"
            )
        depth = float(self.contacts.penetration(start[None])[0])
        raise UserError(
            f"{text} sinks the key {depth:.4f} into the lock (at most {PENETRATION_TOLERANCE})"
        )

    def _observation(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Observations (N, 23) and site positions (N, 3, 3) of full-physics states."""
        qpos = states[:, self._qpos : self._qpos + 7]
        sites = site_positions(qpos)
        obs = np.empty((states.shape[0], OBS_DIM), dtype=np.float32)
        obs[:, 0:7] = qpos
        obs[:, 7:14] = states[:, self._qvel : self._qvel + 7]
        obs[:, 14:] = sites.reshape(-1, 9)
        return obs, sites

    def _fresh(self, starts: np.ndarray) -> np.ndarray:
        fresh = np.zeros((starts.shape[0], self._sim.nstate))
        fresh[:, self._qpos : self._qpos + 7] = starts
        return fresh

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Begin one episode per row of ``starts`` (N, 7), velocity 0; observations (N, 23)."""
        starts = self._checked(starts)
        if starts.shape[0] != self.num_envs:
            self._sim.allocate(starts.shape[0])
        self._state[:] = self._fresh(starts)
        return self._observation(self._state)[0]

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Restart the episodes ``index`` from ``starts`` (velocity 0); their observations."""
        fresh = self._fresh(self._checked(starts))
        self._state[np.asarray(index, dtype=np.int64)] = fresh
        return self._observation(fresh)[0]

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = the joint angles of observations: their first 7 entries (float32 there)."""
        return np.asarray(obs, dtype=np.float64)[:, :7].copy()

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Observations at joint angles (N, 7) with velocity 0, for probing value functions."""
        return self._observation(self._fresh(self._checked(states)))[0]

    # -- dynamics -------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every episode by one step of 0.01 under the torques ``actions`` (N, 7),
        clipped to ±1. Success (9-D distance < 0.03) and a tip outside the 0.4 sphere (a
        failure) terminate."""
        return self._outcome(self._advance_all(actions))

    def _outcome(self, states: np.ndarray) -> StepResult:
        obs, sites = self._observation(states)
        success = site_distance(sites) < SUCCESS_DISTANCE
        failed = ~tip_in_sphere(sites) | ~np.isfinite(obs).all(axis=1)
        terminated = success | failed
        return StepResult(obs, success.astype(np.float32), terminated, success)
