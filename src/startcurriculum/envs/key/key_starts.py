"""The key insertion's feasible starts: random walks of the arm from the goal, cached on disk.

The authors' released implementation ships about 230 000 joint configurations found by
random walks from the goal with the key tip kept inside the 0.4 sphere (docs/paper-settings.md
§5). :func:`generate_starts` makes such a set, deterministically from a seed:

- The set begins with :func:`extraction_path` (row 0 the goal): the insertion of paper §5.3
  backwards, out of the lock by inverse kinematics. Random walks alone stay inside the lock
  (20 000 states of walks from the goal never lift the tip above the second layer): leaving
  it takes a turn of the key that random torques do not find, just as inserting it does.
- ``walks`` walks step together (one :class:`mujoco.rollout.Rollout` call per ``stride``
  simulator steps) under random torques 𝒩(0, ``torque_scale``²) per joint, clipped to ±1 and
  held for the ``stride`` (white noise per 0.01 s step barely moves the heavily damped
  shoulder), through the arm's own dynamics with the lock's contacts. The first walks start
  at rows of the path.
- After every ``stride`` steps each walk's joint angles (velocity dropped; clipped into the
  joint ranges, which MuJoCo's soft limits overshoot by a hair) join the set when they are a
  feasible start (:func:`~startcurriculum.envs.key.key_insertion.feasible_configurations`: the
  tip inside the sphere, no penetration of the lock deeper than the tolerance) and the tip
  stayed inside the sphere on every step since the last record.
- A walk that broke either rule, or ran ``walk_length`` steps, restarts at rest from a state
  of the set: one of the tip's height bands (:data:`HEIGHT_BAND` high, from the floor up)
  that the set has reached is drawn uniformly, then a state of that band uniformly. Drawing
  states uniformly instead left 94 % of a 230 000 set with the tip inside the lock (the
  walks start where most states already are, and seldom get out), where the paper's set
  spans the space above the lock too. Every state is reachable from the goal through the
  chain of states its walk recorded (``parents``: the row each state's walk recorded before
  it, −1 for the goal).

:func:`load_starts` caches a set under :func:`cache_dir` as an ``.npz`` with a SHA-256 of its
arrays and of everything that made them (the model's constants, the generator's options); a
file that is unreadable, altered, or made otherwise is regenerated, never trusted.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from startcurriculum.envs.key.key_insertion import (
    GOAL_QPOS,
    IN_LOCK_Z,
    JOINT_HIGH,
    JOINT_LOW,
    KILL_RADIUS,
    LOCK_BOXES,
    PENETRATION_TOLERANCE,
    SITES,
    ContactCheck,
    build_model,
    feasible_configurations,
    site_positions,
    tip_in_sphere,
    tool_poses,
)
from startcurriculum.envs.mujoco.mujoco_maze import BatchedRollout, require_mujoco

#: the size of the authors' released set
PAPER_STARTS = 230_000
#: bump when the generator changes what it makes from the same options
GENERATOR_VERSION = 3
#: the share of the authors' released set with the key's tip in the lock (below the first
#: plate's mid-plane, :data:`~startcurriculum.envs.key.key_insertion.IN_LOCK_Z`): its
#: ``..._states_inside.npy`` holds 70,569 of the ``key_starts_230k_...`` set's states, every
#: one with the tip below z = −0.55 (docs/settings.md §5.3)
IN_LOCK_SHARE = 70_569 / PAPER_STARTS
#: the tip-height bands over which walks restart evenly (m), counted up from the goal's tip
#: height (docs/paper-settings.md §5: the tip's target z = −0.70, just above the floor)
HEIGHT_BAND = 0.05
FLOOR_Z = -0.70
CACHE_ENV = "STARTCURRICULUM_CACHE"
#: y of the key's axis on the way through the slot
SLOT_Y = 0.31


def cache_dir() -> Path:
    """``$STARTCURRICULUM_CACHE``, else ``$XDG_CACHE_HOME/startcurriculum``, else
    ``~/.cache/startcurriculum``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "startcurriculum"


def _tip_and_frame(qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    position, rotation = tool_poses(qpos)
    return position + rotation @ SITES[0], rotation


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _axis_angle(rotation: np.ndarray) -> np.ndarray:
    """The (small-angle) rotation vector of rotation matrices (..., 3, 3)."""
    r = rotation
    return 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )


def _solve_pose(q: np.ndarray, tip: np.ndarray, frame: np.ndarray, iterations: int = 30):
    """Joint angles near ``q`` that put the key tip at ``tip`` with the key's frame at
    ``frame``: damped least squares on the 6-D pose error, finite-difference Jacobian."""
    eps = 1e-6
    error = np.zeros(6)
    for _ in range(iterations):
        probes = q + np.vstack([np.zeros(7), eps * np.eye(7)])
        tips, frames = _tip_and_frame(probes)
        error = np.concatenate([tip - tips[0], _axis_angle(frame @ frames[0].T)])
        if np.linalg.norm(error) < 1e-7:
            break
        jacobian = (
            np.concatenate([(tips[1:] - tips[0]).T, _axis_angle(frames[1:] @ frames[0].T).T]) / eps
        )
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-4 * np.eye(6), error)
        q = np.clip(q + step, JOINT_LOW, JOINT_HIGH)
    return q, float(np.linalg.norm(error))


def extraction_path(resolution: float = 0.002) -> np.ndarray:
    """A joint path (P, 7) from the goal out of the lock, the insertion of paper §5.3
    backwards: with the key upright above (0, 0.31), turn it 90° (bits from +y to +x, clear
    of the ledge), lift the bits into the second layer, turn back (bits along the slot),
    lift the key out through the first layer until its tip is at z = −0.4. Waypoints every
    ``resolution`` of tip travel or degree of turn, each solved by inverse kinematics from the
    previous one; row 0 is the goal."""
    q = GOAL_QPOS.copy()
    tip, frame = _tip_and_frame(q[None])
    tip, frame = tip[0], frame[0]
    x_axis = frame[:, 0].copy()
    x_axis[2] = 0.0
    x_axis /= np.linalg.norm(x_axis)
    upright = np.stack([x_axis, np.cross([0.0, 0.0, 1.0], x_axis), [0.0, 0.0, 1.0]], axis=1)
    # The key and its bits span 0.112 along y, the slot 0.129 from y = 0.274: the axis
    # passes where it lies at y ∈ [0.302, 0.319].
    bottom = np.array([0.0, SLOT_Y, tip[2] + 0.004])
    in_layer = np.array([0.0, SLOT_Y, -0.628])
    plan = [
        (bottom, 0.0),
        (bottom, -np.pi / 2),
        (in_layer, -np.pi / 2),
        (in_layer, 0.0),
        (np.array([0.0, SLOT_Y, -0.40]), 0.0),
    ]
    path = [q]
    here, yaw = tip, 0.0
    for target, target_yaw in plan:
        n = int(
            max(
                np.linalg.norm(target - here) / resolution,
                abs(target_yaw - yaw) / np.radians(1.0),
                1,
            )
        )
        for s in np.linspace(0.0, 1.0, n + 1)[1:]:
            q, _ = _solve_pose(
                q, here + s * (target - here), _yaw(yaw + s * (target_yaw - yaw)) @ upright
            )
            path.append(q)
        here, yaw = target, target_yaw
    return np.array(path)


def generate_starts(
    count: int,
    seed: int = 0,
    walks: int = 500,
    stride: int = 10,
    walk_length: int = 1000,
    torque_scale: float = 1.0,
    in_lock_share: float | None = IN_LOCK_SHARE,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` feasible starts (count, 7), row 0 the goal, and each row's parent row (see
    the module docstring). With ``in_lock_share`` s, at most ⌈s · count⌉ of them have the
    key's tip in the lock (the extraction path's included): once that many are found, walks
    go on through the lock without recording there, until the rest are found above it (their
    parents stay the rows their walks recorded last). None records every feasible state."""
    require_mujoco()
    if count < 1 or walks < 1 or stride < 1 or walk_length < stride:
        raise ValueError("count, walks and stride must be positive and walk_length >= stride")
    if in_lock_share is not None and not 0.0 < in_lock_share <= 1.0:
        raise ValueError(f"in_lock_share must be in (0, 1] or None, got {in_lock_share!r}")
    quota = count if in_lock_share is None else int(np.ceil(in_lock_share * count))
    rng = np.random.default_rng([seed, 11])
    model = build_model()
    sim = BatchedRollout(model, stride, threads=1)
    contacts = ContactCheck()
    qpos = sim.qpos
    states = np.empty((count, 7))
    parents = np.empty(count, dtype=np.int64)
    path = extraction_path()[:count]
    found = path.shape[0]
    states[:found], parents[:found] = path, np.arange(found) - 1
    in_lock = int(in_lock_mask(path).sum())
    sim.allocate(walks)
    band = np.empty(count, dtype=np.int64)  # each state's tip-height band
    band[:found] = _bands(states[:found])
    last = rng.integers(found, size=walks)  # the row each walk recorded last
    sim.state[:, qpos : qpos + 7] = states[last]
    age = np.zeros(walks, dtype=np.int64)
    try:
        while found < count:
            torques = rng.standard_normal((walks, 1, model.nu)) * torque_scale
            np.clip(torques, -1.0, 1.0, out=sim.control)  # held for the stride
            sim.advance()
            age += stride
            path = sim.substates[:, :, qpos : qpos + 7].reshape(-1, 7)
            stayed = tip_in_sphere(site_positions(path)).reshape(walks, stride).all(axis=1)
            q = np.clip(sim.state[:, qpos : qpos + 7], JOINT_LOW, JOINT_HIGH)
            ok = np.array(stayed)
            ok[ok] = feasible_configurations(q[ok], contacts)
            record = ok.copy()
            if in_lock >= quota:  # the lock's share is full: record above it only
                record &= ~in_lock_mask(q)
            keep = np.flatnonzero(record)[: count - found]
            inside = in_lock_mask(q[keep])
            if in_lock + int(inside.sum()) > quota:  # the states in the lock up to the quota
                keep = keep[~inside | (np.cumsum(inside) <= quota - in_lock)]
            in_lock += int(in_lock_mask(q[keep]).sum())
            rows = found + np.arange(keep.shape[0])
            states[rows], parents[rows] = q[keep], last[keep]
            band[rows] = _bands(q[keep])
            last[keep] = rows
            found += keep.shape[0]
            restart = np.flatnonzero(~ok | (age >= walk_length))
            if restart.shape[0]:
                picks = _restart_rows(band[:found], restart.shape[0], rng)
                sim.state[restart] = 0.0
                sim.state[restart, qpos : qpos + 7] = states[picks]
                last[restart], age[restart] = picks, 0
    finally:
        sim.close()
        contacts.close()
    return states, parents


def in_lock_mask(q: np.ndarray) -> np.ndarray:
    """True where joint angles (N, 7) put the key's tip in the lock (z < ``IN_LOCK_Z``)."""
    return site_positions(np.asarray(q, dtype=np.float64).reshape(-1, 7))[:, 0, 2] < IN_LOCK_Z


def _bands(q: np.ndarray) -> np.ndarray:
    """The tip-height band of each configuration (0: the lowest, at the lock's floor)."""
    tip_z = site_positions(q)[:, 0, 2]
    return np.floor((tip_z - FLOOR_Z) / HEIGHT_BAND).astype(np.int64)


def _restart_rows(band: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` rows of the set, each band that holds states equally likely, then each of its
    states (weights 1 / the size of the state's band, normalised)."""
    _, inverse, sizes = np.unique(band, return_inverse=True, return_counts=True)
    weights = 1.0 / sizes[inverse]
    return rng.choice(band.shape[0], size=n, p=weights / weights.sum())


def fingerprint(count: int, seed: int) -> str:
    """Everything a cached set depends on, as one string."""
    import mujoco

    return json.dumps(
        {
            "generator": GENERATOR_VERSION,
            "count": count,
            "seed": seed,
            "mujoco": mujoco.__version__,
            "goal": GOAL_QPOS.tolist(),
            "low": JOINT_LOW.tolist(),
            "high": JOINT_HIGH.tolist(),
            "kill_radius": KILL_RADIUS,
            "tolerance": PENETRATION_TOLERANCE,
            "lock": LOCK_BOXES,
            "height_band": HEIGHT_BAND,
            "in_lock_share": IN_LOCK_SHARE,
            "in_lock_z": IN_LOCK_Z,
        },
        sort_keys=True,
    )


def _checksum(states: np.ndarray, parents: np.ndarray, stamp: str) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(states, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(parents, dtype="<i8").tobytes())
    digest.update(stamp.encode())
    return digest.hexdigest()


def cache_path(count: int, seed: int, directory: Path | None = None) -> Path:
    directory = cache_dir() if directory is None else Path(directory)
    return directory / f"key-insertion-starts-v{GENERATOR_VERSION}-seed{seed}-{count}.npz"


def read_cached(path: Path, count: int, seed: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The set stored at ``path``, or None when it is missing, unreadable, or fails its
    checksum or fingerprint."""
    stamp = fingerprint(count, seed)
    try:
        with np.load(path, allow_pickle=False) as archive:
            states = np.asarray(archive["states"], dtype=np.float64)
            parents = np.asarray(archive["parents"], dtype=np.int64)
            stored_stamp = str(archive["fingerprint"])
            stored_sum = str(archive["sha256"])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None
    if states.shape != (count, 7) or parents.shape != (count,) or stored_stamp != stamp:
        return None
    if _checksum(states, parents, stamp) != stored_sum:
        return None
    return states, parents


def write_cached(path: Path, states: np.ndarray, parents: np.ndarray, seed: int) -> None:
    """Store a set atomically (a temporary file renamed into place)."""
    stamp = fingerprint(states.shape[0], seed)
    _write_npz(
        path,
        states=states,
        parents=parents,
        fingerprint=np.array(stamp),
        sha256=np.array(_checksum(states, parents, stamp)),
    )


def _write_npz(path: Path, **arrays: np.ndarray) -> None:
    """``np.savez`` to a temporary file renamed into place: readers see all of it or none."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".npz.part")
    try:
        with os.fdopen(handle, "wb") as stream:
            # numpy's stub lets ``**arrays`` match its ``allow_pickle: bool`` keyword
            np.savez(stream, **arrays)  # type: ignore[arg-type]
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


#: bump when the feasibility check changes its verdicts (the tables of SG's probes are stale)
PROBE_TABLE_VERSION = 1


class ProbeTableCache:
    """The feasibility of SG's probes around a cached start set, one ``.npz`` per Δ beside
    the set (a :class:`~startcurriculum.selection.probes.ProbeStore`).

    A table holds 2 × 7 verdicts per start (the probes ± Δ per joint), packed into bits,
    with a SHA-256 over them, the starts and everything the verdicts depend on; a table that
    is unreadable, altered, or made for other starts or another check is recomputed, never
    trusted. An unwritable cache costs a recomputation in the next process, nothing else.
    """

    def __init__(self, count: int, seed: int, directory: Path | None = None):
        self.count, self.seed = int(count), int(seed)
        self.directory = cache_dir() if directory is None else Path(directory)

    def path(self, delta: float) -> Path:
        name = f"key-insertion-probes-v{GENERATOR_VERSION}.{PROBE_TABLE_VERSION}"
        return self.directory / f"{name}-seed{self.seed}-{self.count}-delta{delta!r}.npz"

    def _stamp(self, delta: float) -> str:
        return json.dumps(
            {"starts": fingerprint(self.count, self.seed), "probes": PROBE_TABLE_VERSION,
             "delta": float(delta)},
            sort_keys=True,
        )  # fmt: skip

    @staticmethod
    def _digest(states: np.ndarray, bits: np.ndarray, stamp: str) -> str:
        digest = hashlib.sha256()
        digest.update(np.ascontiguousarray(states, dtype="<f8").tobytes())
        digest.update(np.ascontiguousarray(bits, dtype=np.uint8).tobytes())
        digest.update(stamp.encode())
        return digest.hexdigest()

    def load(self, delta: float, states: np.ndarray) -> np.ndarray | None:
        stamp = self._stamp(delta)
        try:
            with np.load(self.path(delta), allow_pickle=False) as archive:
                bits = np.asarray(archive["bits"], dtype=np.uint8)
                shape = tuple(int(k) for k in archive["shape"])
                stored_stamp, stored_sum = str(archive["fingerprint"]), str(archive["sha256"])
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
            return None
        if stored_stamp != stamp or len(shape) != 2 or shape[0] != states.shape[0]:
            return None
        if self._digest(states, bits, stamp) != stored_sum:
            return None
        table = np.unpackbits(bits, count=shape[0] * shape[1]).astype(bool)
        return table.reshape(shape)

    def save(self, delta: float, states: np.ndarray, table: np.ndarray) -> None:
        stamp = self._stamp(delta)
        bits = np.packbits(np.asarray(table, dtype=bool).ravel())
        with contextlib.suppress(OSError):
            _write_npz(
                self.path(delta),
                bits=bits,
                shape=np.array(table.shape),
                fingerprint=np.array(stamp),
                sha256=np.array(self._digest(states, bits, stamp)),
            )


def load_starts(
    count: int = PAPER_STARTS, seed: int = 0, directory: Path | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The set of ``count`` starts from ``seed``: read from the cache, else generated and
    cached (minutes for the paper's 230 000 on one core)."""
    path = cache_path(count, seed, directory)
    cached = read_cached(path, count, seed)
    if cached is not None:
        return cached
    states, parents = generate_starts(count, seed)
    # An unwritable cache costs a regeneration next time, nothing else.
    with contextlib.suppress(OSError):
        write_cached(path, states, parents, seed)
    return states, parents


def initial_indices(states: np.ndarray, k: int = 100) -> np.ndarray:
    """The ``k`` rows nearest the goal (Euclidean in joint angles), the goal's own first:
    the first curriculum iterations start there."""
    distance = np.linalg.norm(np.asarray(states) - GOAL_QPOS, axis=1)
    k = min(k, distance.shape[0])
    return np.sort(np.argpartition(distance, k - 1)[:k])
