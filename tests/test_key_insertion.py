"""The MuJoCo key insertion (docs/paper-settings.md §5) against the physics that matters.

Geometry: the first plate layer spans z ∈ [-0.575, -0.525] with the slot x ∈ [-0.032, 0.032],
y ∈ [0.274, 0.403]; the ledge under the second layer lies at y ∈ [0.355, 0.405]; the key's
bits stick out 0.084 from its axis.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import gymnasium as gym  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import startcurriculum  # noqa: E402, F401  (registers the Gymnasium ids)
from startcurriculum.envs import make_task  # noqa: E402
from startcurriculum.envs.key import key_insertion as K  # noqa: E402
from startcurriculum.envs.key import key_starts as S  # noqa: E402
from startcurriculum.envs.key.task import make_key_insertion  # noqa: E402
from startcurriculum.errors import UserError  # noqa: E402

COUNT = 1500
PLATE_TOP = -0.525
K_SLOT_Y = S.SLOT_Y


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("key-cache")


@pytest.fixture(scope="module")
def task(cache):
    task = make_key_insertion(starts=COUNT, cache=cache)
    yield task
    task.close()


@pytest.fixture(scope="module")
def path():
    return S.extraction_path()


def pressed_down(q: np.ndarray, force: float, steps: int = 300) -> np.ndarray:
    """The key tip's heights (steps,) while a downward force on the key (applied at its
    centre of mass, far beyond what the ±1 torques can resist) presses it, from rest at q."""
    model = K.build_model()
    data = mujoco.MjData(model)
    data.qpos[:] = q
    key = model.body("key").id
    tip = model.site("tip").id
    heights = []
    for _ in range(steps):
        data.xfrc_applied[key, 2] = -force
        mujoco.mj_step(model, data)
        heights.append(data.site_xpos[tip, 2])
    return np.array(heights)


def move_tip(q, target):
    """Joint angles near q that put the tip at target with the key's frame unchanged."""
    position, frame = K.tool_poses(q[None])
    return S._solve_pose(q, target, frame[0])[0]


def test_model_is_pushers_arm_with_the_key_tasks_joints():
    model = K.build_model()
    assert (model.nq, model.nv, model.nu) == (7, 7, 7)
    np.testing.assert_allclose(model.opt.timestep, 0.01)
    np.testing.assert_allclose(model.opt.gravity, 0.0)
    np.testing.assert_allclose(model.jnt_range, np.stack([K.JOINT_LOW, K.JOINT_HIGH], 1))
    np.testing.assert_allclose(model.dof_damping, [10, 10, 0.1, 1, 0.1, 0.1, 0.1])
    np.testing.assert_allclose(model.dof_armature, 0.04)
    np.testing.assert_allclose(model.actuator_ctrlrange, np.tile([-1.0, 1.0], (7, 1)))
    np.testing.assert_allclose(model.actuator_gear[:, 0], 1.0)
    names = {model.body(i).name for i in range(model.nbody)}
    assert {"key", "lock"} <= names and not {"object", "goal", "tips_arm"} & names


def test_numpy_kinematics_match_mujoco():
    model = K.build_model()
    data = mujoco.MjData(model)
    q = np.random.default_rng(0).uniform(K.JOINT_LOW, K.JOINT_HIGH, size=(20, 7))
    ours = K.site_positions(q)
    for i in range(q.shape[0]):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(ours[i], data.site_xpos[:3], atol=1e-12)


def test_numpy_kinematics_are_the_matrix_chain_bit_for_bit():
    # tool_poses leaves out the products by exact 0s and 1s: the same values as the plain
    # chain of 3 × 3 products (as it was written before)
    q = np.random.default_rng(1).uniform(K.JOINT_LOW, K.JOINT_HIGH, size=(300, 7))
    position = np.broadcast_to(K.BASE, (300, 3)).copy()
    rotation = np.broadcast_to(np.eye(3), (300, 3, 3)).copy()
    for k, (axis, offset) in enumerate(K._CHAIN):
        rotation = rotation @ K._rotations(axis, q[:, k])
        position += rotation @ np.asarray(offset)
    ours = K.tool_poses(q)
    np.testing.assert_array_equal(ours[0], position)
    np.testing.assert_array_equal(ours[1], rotation)


def test_lock_geometry_pieces_equal_numpys_reductions_bit_for_bit(path):
    # the penetration bounds sum over coordinates by hand (box SDF, overlaps, edge axes,
    # near pairs): the same values as numpy's reductions, np.cross and np.linalg.norm
    from startcurriculum.envs.key import key_geometry as G

    rng = np.random.default_rng(2)
    points, centre, half = rng.normal(size=(300, 3)), rng.normal(size=3), rng.uniform(size=3)
    q = np.abs(points - centre) - half
    reference = np.sqrt((np.maximum(q, 0.0) ** 2).sum(axis=-1)) + np.minimum(q.max(-1), 0.0)
    np.testing.assert_array_equal(G.box_sdf(points, centre, half), reference)

    geometry = K.ContactCheck().geometry
    position, rotation = K.tool_poses(states_around_the_lock(path, 300, seed=1))
    tolerance = K.PENETRATION_TOLERANCE
    probe, geom, box, axis, offset, normal = geometry._near_pairs(position, rotation, tolerance)
    centres, _, extents = geometry._poses(position, rotation)
    near = (centres + extents > geometry._lock_low + tolerance) & (
        centres - extents < geometry._lock_high - tolerance
    )
    p, g = np.nonzero(near.all(axis=-1))
    gap = (
        extents[p, g][:, None, :]
        + geometry.box_halves
        - np.abs(centres[p, g][:, None, :] - geometry.box_centres)
    )
    pair, b = np.nonzero((gap > tolerance).all(axis=-1))
    np.testing.assert_array_equal(probe, p[pair])
    np.testing.assert_array_equal(geom, g[pair])
    np.testing.assert_array_equal(box, b)
    np.testing.assert_array_equal(normal, gap[pair, b].min(axis=-1))
    assert probe.shape[0] > 100

    crosses = np.cross(axis[:, None, :], np.eye(3)[None, :, :])
    crosses /= np.maximum(np.linalg.norm(crosses, axis=-1, keepdims=True), 1e-12)
    n = np.concatenate([axis[:, None, :], crosses], axis=1)
    along = np.abs((n * axis[:, None, :]).sum(axis=-1))
    cylinder = geometry.cylinders[geom][:, None]
    radius = geometry.radii[geom][:, None]
    spread = np.where(cylinder, radius * np.sqrt(np.maximum(1.0 - along**2, 0.0)), 0.0)
    spread = spread + np.where(cylinder, 0.0, radius)
    width = (np.abs(n) * geometry.box_halves[box][:, None, :]).sum(axis=-1)
    overlap = geometry.halves[geom][:, None] * along + spread + width
    overlap = overlap - np.abs((n * offset[:, None, :]).sum(axis=-1))
    np.testing.assert_array_equal(
        geometry._upper_edges(axis, offset, geom, box), overlap.min(axis=1)
    )


def test_goal_configuration_is_a_success_at_distance_0_0282(task):
    distance = K.site_distance(K.site_positions(K.GOAL_QPOS[None]))[0]
    assert distance == pytest.approx(0.0282, abs=5e-5)
    obs = task.reset(K.GOAL_QPOS[None])
    assert obs.shape == (1, 23) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[0, :7], K.GOAL_QPOS, atol=1e-6)
    np.testing.assert_allclose(obs[0, 7:14], 0.0)
    result = task.step(np.zeros((1, 7)))
    assert result.success[0] and result.terminated[0] and result.reward[0] == 1.0


def test_a_state_away_from_the_goal_is_no_success(task, path):
    task.reset(path[-1][None])  # key out of the lock
    result = task.step(np.zeros((1, 7)))
    assert not result.success[0] and not result.terminated[0] and result.reward[0] == 0.0


def test_key_cannot_pass_through_a_plate(path):
    above_plate = move_tip(path[-1], np.array([0.15, 0.31, PLATE_TOP + 0.025]))
    tip = K.site_positions(above_plate[None])[0, 0]
    np.testing.assert_allclose(tip, [0.15, 0.31, PLATE_TOP + 0.025], atol=1e-4)
    heights = pressed_down(above_plate, force=50.0)
    assert heights.min() < PLATE_TOP + 0.005  # the force drove the key onto the plate
    assert heights.min() > PLATE_TOP - K.PENETRATION_TOLERANCE  # and it stayed on top
    assert heights[-1] > PLATE_TOP - K.PENETRATION_TOLERANCE
    # the same force over the slot, with the key upright and its bits along the slot, sinks
    # the key below the plate's top
    above_slot = move_tip(path[-1], np.array([0.0, K_SLOT_Y, PLATE_TOP + 0.025]))
    assert pressed_down(above_slot, force=50.0).min() < PLATE_TOP - 0.02


def test_leaving_the_sphere_terminates_as_a_failure(task, path):
    task.reset(path[-1][None])
    outside = np.zeros(7)  # the arm stretched out along +x: the tip 1.1 from the keyhole
    assert not K.tip_in_sphere(K.site_positions(outside[None]))[0]
    task._state[0, task._qpos : task._qpos + 7] = outside
    result = task.step(np.zeros((1, 7)))
    assert result.terminated[0] and not result.success[0] and result.reward[0] == 0.0


def test_starts_fall_into_the_lock_or_above_it(task, path):
    """The goal's tip is in the lock, the extraction path's last state's above it; every start
    is in exactly one group, and the test's plate top is the task's."""
    assert K.IN_LOCK_Z == -0.55  # the released code's split, under the plate's top face
    states = np.stack([K.GOAL_QPOS, path[-1], *task.start_space.states[:200]])
    groups = task.start_groups(states)
    assert set(groups) == {"in_lock", "above_lock"}
    assert groups["in_lock"][0] and groups["above_lock"][1]
    np.testing.assert_array_equal(groups["in_lock"], ~groups["above_lock"])
    tip_z = K.site_positions(states)[:, 0, 2]
    np.testing.assert_array_equal(groups["in_lock"], tip_z < K.IN_LOCK_Z)


def test_infeasible_starts_are_refused_by_name(task, path):
    outside = np.zeros(7)
    with pytest.raises(UserError, match="outside the 0.4 sphere"):
        task.reset(outside[None])
    beyond = K.GOAL_QPOS.copy()
    beyond[3] = 0.2  # elbow flex above its range [-2.3213, 0]
    with pytest.raises(UserError, match="r_elbow_flex_joint"):
        task.reset(beyond[None])
    sunk = move_tip(path[-1], np.array([0.15, 0.3, -0.56]))  # tip inside a plate
    with pytest.raises(UserError, match="into the lock"):
        task.reset(sunk[None])
    with pytest.raises(UserError):
        task.start_space.check_start(outside)


def test_the_insertion_sequence_exists(path):
    # The extraction path backwards is an insertion: from above the slot to the goal, each
    # configuration and four interpolated ones between neighbours a feasible start.
    insertion = path[::-1]
    sites = K.site_positions(insertion)
    assert sites[0, 0, 2] > PLATE_TOP + 0.1  # the whole key above the first layer
    assert K.site_distance(sites[-1:])[0] < K.SUCCESS_DISTANCE
    s = np.linspace(0.0, 1.0, 5, endpoint=False)[None, :, None]
    dense = (insertion[:-1, None] + s * np.diff(insertion, axis=0)[:, None]).reshape(-1, 7)
    contacts = K.ContactCheck()
    assert K.feasible_configurations(dense, contacts).all()
    # the key turned: the bits point along +y at the goal and along +x on the way
    _, frames = K.tool_poses(insertion)
    bits = -frames[:, :, 1]
    assert bits[-1, 1] > 0.99 and bits[:, 0].max() > 0.99
    # pulling the key straight up from the goal instead hits the ledge
    tip = K.site_positions(K.GOAL_QPOS[None])[0, 0]
    q, straight = K.GOAL_QPOS.copy(), []
    for z in np.arange(tip[2], -0.60, 0.002):
        q = move_tip(q, np.array([tip[0], tip[1], z]))
        straight.append(q)
    assert contacts.penetration(np.array(straight)).max() > K.PENETRATION_TOLERANCE
    contacts.close()


def states_around_the_lock(path, count, seed):
    """Joint angles near the insertion path (the key in, at and above the lock), about
    half of them sinking it deeper than the tolerance."""
    rng = np.random.default_rng(seed)
    base = path[rng.integers(path.shape[0], size=count)]
    q = base + rng.normal(0.0, 0.04, size=base.shape) * rng.uniform(0.0, 1.5, size=(count, 1))
    q = np.clip(q, K.JOINT_LOW, K.JOINT_HIGH)
    return q[K.tip_in_sphere(K.site_positions(q))]


def test_penetration_bounds_of_a_key_pressed_into_a_plate(path):
    # the key upright, its flat tip 5 mm below the first plate's top, well off the slot: the
    # cylinder's end face is in the plate, the nearest way out is straight up
    sunk = move_tip(path[-1], np.array([0.15, 0.3, PLATE_TOP - 0.005]))
    _, frame = K.tool_poses(sunk[None])
    assert abs(frame[0, 2, 2]) > 0.99
    geometry = K.ContactCheck().geometry
    lower, upper = geometry.bounds(*K.tool_poses(sunk[None]))
    assert lower[0] == pytest.approx(0.005, abs=2e-4) and upper[0] == pytest.approx(0.005, abs=2e-4)
    above = move_tip(path[-1], np.array([0.15, 0.3, PLATE_TOP + 0.005]))
    assert geometry.bounds(*K.tool_poses(above[None]))[1][0] == 0.0


def test_numpy_penetration_check_agrees_with_mujoco(path):
    from startcurriculum.envs.key.key_geometry import BEYOND, UNDECIDED, WITHIN

    q = states_around_the_lock(path, 3000, seed=0)
    contacts = K.ContactCheck()
    mujoco_depth = contacts.penetration(q)
    poses = K.tool_poses(q)
    tolerance = K.PENETRATION_TOLERANCE
    lower, upper = contacts.geometry.bounds(*poses)
    verdict = contacts.geometry.classify(*poses, tolerance)
    # both kinds of states are there, and the verdicts follow the bounds
    assert 0.2 < (mujoco_depth > tolerance).mean() < 0.8
    assert np.all(lower <= upper)
    np.testing.assert_array_equal(verdict == WITHIN, upper <= tolerance)
    np.testing.assert_array_equal(verdict == BEYOND, lower > tolerance)
    assert (verdict == UNDECIDED).mean() < 0.03  # those go to MuJoCo
    # MuJoCo's depth lies within the bounds (its cylinder-box contacts sometimes report a
    # face's overlap, not the shortest way out: a few states lie above the upper bound)
    outside = (mujoco_depth < lower - 1e-4) | (mujoco_depth > upper + 1e-4)
    assert outside.mean() < 0.05
    # the check (numpy, MuJoCo for the undecided) disagrees with MuJoCo on a handful of
    # states, and only where MuJoCo's depth lies outside the bounds
    ours = contacts.within(q, tolerance, poses)
    disagree = ours != (mujoco_depth <= tolerance)
    assert disagree.mean() < 0.005
    assert np.all(outside[disagree])
    contacts.close()


def test_cached_starts_satisfy_every_constraint(task, cache):
    states = task.start_space.states
    assert states.shape == (COUNT, 7)
    np.testing.assert_array_equal(states[0], K.GOAL_QPOS)
    assert np.all((states >= K.JOINT_LOW) & (states <= K.JOINT_HIGH))
    assert K.tip_in_sphere(K.site_positions(states)).all()
    # penetration, by MuJoCo's contacts at every state, one at a time
    model = K.build_model()
    data = mujoco.MjData(model)
    deepest = 0.0
    for q in states:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        for k in range(data.ncon):
            deepest = max(deepest, -data.contact[k].dist)
    assert deepest <= K.PENETRATION_TOLERANCE
    _, parents = S.load_starts(COUNT, 0, cache)
    assert parents[0] == -1 and np.all(parents[1:] < np.arange(1, COUNT))
    # some starts have the key out of the lock, some in it
    tips = K.site_positions(states)[:, 0, 2]
    assert (tips > PLATE_TOP).any() and (tips < -0.6).any()


def test_starts_are_deterministic_and_a_corrupted_cache_is_regenerated(tmp_path):
    first, parents = S.load_starts(600, 3, tmp_path)
    path = S.cache_path(600, 3, tmp_path)
    assert path.is_file()
    again, _ = S.load_starts(600, 3, tmp_path)
    np.testing.assert_array_equal(first, again)
    other, _ = S.generate_starts(600, 4)
    assert not np.array_equal(first, other)
    # alter one state inside the file: the checksum fails, the set is made afresh
    with np.load(path, allow_pickle=False) as archive:
        tampered = {name: archive[name] for name in archive.files}
    tampered["states"] = tampered["states"].copy()
    tampered["states"][5, 2] += 0.1
    np.savez(path, **tampered)
    assert S.read_cached(path, 600, 3) is None
    restored, _ = S.load_starts(600, 3, tmp_path)
    np.testing.assert_array_equal(restored, first)
    path.write_bytes(b"not an npz")
    assert S.read_cached(path, 600, 3) is None
    np.testing.assert_array_equal(S.load_starts(600, 3, tmp_path)[0], first)


def test_batched_stepping_equals_stepping_each_episode_alone(task):
    starts = task.start_space.states[[0, 100, 700]]
    actions = np.random.default_rng(0).uniform(-1, 1, size=(20, 3, 7))
    task.reset(starts)
    for a in actions:
        batched = task.step(a).obs
    for i in range(3):
        task.reset(starts[i : i + 1])
        for a in actions:
            alone = task.step(a[i : i + 1]).obs
        np.testing.assert_array_equal(alone[0], batched[i])


def test_the_start_space_and_the_initial_starts(task):
    space = task.start_space
    assert space.cells is None and space.dim == 7 and space.evaluation_size == 100
    np.testing.assert_array_equal(space.goal_state, K.GOAL_QPOS)
    assert space.initial.shape == (100,) and 0 in space.initial
    near = np.linalg.norm(space.states[space.initial] - K.GOAL_QPOS, axis=1).max()
    assert (
        near
        <= np.linalg.norm(space.states - K.GOAL_QPOS, axis=1)[
            np.setdiff1d(np.arange(COUNT), space.initial)
        ].min()
    )
    rng = np.random.default_rng(0)
    evaluation = space.evaluation_starts(1, rng)
    assert evaluation.shape == (100, 7) and len(np.unique(evaluation, axis=0)) == 100


def test_sg_probes_outside_the_joint_range_count_as_blocked(task):
    from startcurriculum.selection.spatial_gradient import probe_gradient_norm

    space = task.start_space
    candidate = K.GOAL_QPOS.copy()  # wrist flex -2.09: its -0.03 probe leaves [-2.094, 0]
    weights = np.arange(1.0, 8.0)

    def predict(states):
        return np.asarray(states) @ weights

    score = probe_gradient_norm(
        predict, candidate[None], predict(candidate[None]), 0.03, space.is_feasible
    )
    plus = candidate + 0.03 * np.eye(7)
    minus = candidate - 0.03 * np.eye(7)
    ok_plus, ok_minus = space.is_feasible(plus), space.is_feasible(minus)
    assert not ok_minus[5] and (ok_plus | ok_minus).any()
    expected = np.where(ok_plus & ok_minus, 0.03 * weights, 0.0)
    expected = np.where(ok_plus & ~ok_minus, 0.5 * 0.03 * weights, expected)
    expected = np.where(~ok_plus & ok_minus, 0.5 * 0.03 * weights, expected)
    assert score[0] == pytest.approx(np.linalg.norm(expected))


def test_sg_probe_tables_are_the_contact_checks_verdicts_cached_with_a_checksum(task, cache):
    from startcurriculum.selection.probes import probe_states

    space = task.start_space
    rng = np.random.default_rng(3)
    candidates = np.concatenate([space.sample_uniform(300, rng), S.GOAL_QPOS[None] + 0.011])
    direct = space.is_feasible(probe_states(candidates, 0.03))
    assert 0 < direct.sum() < direct.shape[0]  # probes near the lock are blocked, others not
    np.testing.assert_array_equal(space.probe_feasibility(candidates, 0.03), direct)
    store = S.ProbeTableCache(COUNT, 0, cache)
    assert store.path(0.03).exists()
    table = store.load(0.03, space.states)
    np.testing.assert_array_equal(table, space.probe_table(0.03))
    assert table.shape == (COUNT, 14)
    # another start set, another Δ or a damaged file: not trusted
    assert store.load(0.03, space.states[::-1]) is None
    assert store.load(0.05, space.states) is None
    raw = bytearray(store.path(0.03).read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    store.path(0.03).write_bytes(bytes(raw))
    assert store.load(0.03, space.states) is None
    fresh = make_key_insertion(starts=COUNT, cache=cache)
    try:  # a new process's set recomputes the damaged table and rewrites it
        np.testing.assert_array_equal(fresh.start_space.probe_table(0.03), table)
        np.testing.assert_array_equal(store.load(0.03, space.states), table)
    finally:
        fresh.close()


def test_pmn_curriculum_selects_among_proposals_of_the_set(task):
    from startcurriculum.curriculum import StartCurriculum
    from startcurriculum.episodes import TrajectoryBatch
    from startcurriculum.performance.network import StartValueNetwork
    from startcurriculum.selection import SpatialGradient

    space = task.start_space
    curriculum = StartCurriculum(
        space,
        StartValueNetwork(space, fit_iters=5),
        SpatialGradient(delta=0.03),
        update_every=2,
        proposals=1000,
        rng=np.random.default_rng(0),
    )
    rng = np.random.default_rng(1)
    first = curriculum.sample(8, rng)
    assert set(map(tuple, first)) <= set(map(tuple, space.states[space.initial]))
    states = space.sample_uniform(200, rng)
    episode = np.repeat(np.arange(20), 10)
    success = np.arange(20) % 2 == 0
    batch = TrajectoryBatch(
        states=states,
        episode=episode,
        success=success,
        lengths=np.full(20, 10),
        starts=states[::10],
    )
    assert not curriculum.observe(batch) and curriculum.observe(batch)
    assert curriculum.candidates.shape == (1000, 7)
    rows = {tuple(row) for row in space.states}
    assert all(tuple(row) in rows for row in curriculum.candidates)
    assert curriculum.probabilities.shape == (1000,)
    assert curriculum.probabilities.sum() == pytest.approx(1.0)


def test_rc_walks_through_the_arms_dynamics(task):
    from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum
    from startcurriculum.experiments.config import TrainConfig

    config = TrainConfig(task="key-insertion", task_options={"starts": COUNT}, curriculum="rc")
    options = config.validate().baseline_options
    assert {key: options[key] for key in ("n_new", "n_old", "walk_steps", "walk_states")} == {
        "n_new": 600, "n_old": 300, "walk_steps": 50, "walk_states": 10000,
    }  # fmt: skip
    rc = ReverseCurriculum(
        task.start_space, task, walk_states=300, walk_steps=50, rng=np.random.default_rng(0)
    )
    states = rc.expand(task.start_space.sample_initial(6, np.random.default_rng(1)))
    assert states.shape == (300, 7)
    assert task.start_space.is_feasible(states).all()
    assert np.abs(states - K.GOAL_QPOS).max() > 0.01  # the walks moved the arm


def test_registered_task_and_gymnasium_face(cache):
    built = make_task("key-insertion", {"starts": COUNT, "cache": str(cache), "horizon": 30})
    assert built.horizon == 30 and built.start_space.size == COUNT
    built.close()
    env = gym.make("startcurriculum/KeyInsertion-v0", starts=COUNT, cache=str(cache), horizon=30)
    obs, info = env.reset(seed=0, options={"start": K.GOAL_QPOS})
    assert obs.shape == (23,) and info["is_success"] is False
    _, reward, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert terminated and not truncated and info["is_success"] and reward == 1.0
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_fig8_presets(tmp_path):
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import plan

    preset = get_preset("fig8")
    assert list(preset.methods) == ["ust", "sg-pmn", "tpg-pmn", "spcrl-pmn", "rc"]
    assert (preset.paper_seeds, preset.paper_iterations) == (10, 4000)
    assert (preset.default_seeds, preset.default_iterations) == (10, 4000)
    jobs = {job.method: job.config for job in plan(preset, 1, 3, tmp_path)}
    for method, config in jobs.items():
        assert config.task == "key-insertion" and config.task_options["horizon"] == 500
        assert config.trpo.batch_size == 50000 and config.trpo.discount == 0.998
        assert (config.trpo.max_kl, config.trpo.damping) == (5e-4, 5e-3)
        assert (config.update_every, config.proposals) == (2, 1000)
        if method == "sg-pmn":
            assert config.selector_options["delta"] == 0.03
        # a PMM needs cells, which a finite start set has not: UST fits a PMN for its maps,
        # RC builds no PM model at all
        expected = "pmm" if method == "rc" else "pmn"
        assert config.performance == expected
        config.validate()
    reduced = get_preset("fig8-reduced")
    assert list(reduced.methods) == ["ust", "sg-pmn"] and reduced.default_seeds == 2
    assert {m["performance"] for m in reduced.methods.values()} == {"pmn"}
    assert reduced.estimated_seconds(workers=2) <= 6 * 3600


@pytest.mark.slow
def test_train_smoke_sg_pmn_through_the_cli(tmp_path, cache):
    out = tmp_path / "key"
    env = {**__import__("os").environ, "STARTCURRICULUM_CACHE": str(cache)}
    result = subprocess.run(
        [
            sys.executable, "-m", "startcurriculum.cli", "train", "--task", "key-insertion",
            "--starts", str(COUNT), "--curriculum", "sg", "--performance", "pmn",
            "--iterations", "2", "--batch-size", "1000", "--update-every", "1",
            "--proposals", "200", "--sg-delta", "0.03", "--horizon", "50",
            "--out", str(out), "--no-progress",
        ],
        capture_output=True, text=True, timeout=600, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["task"] == "key-insertion" and config["task_options"]["starts"] == COUNT
    with (out / "metrics.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) >= 2
    for row in rows:  # evaluation reports the starts in the lock and above it apart
        parts = [float(row[f"success_rate_{g}"]) for g in ("in_lock", "above_lock")]
        assert all(np.isnan(p) or 0.0 <= p <= 1.0 for p in parts)
        overall = float(row["success_rate"])
        low, high = np.nanmin(parts), np.nanmax(parts)
        assert low - 1e-9 <= overall <= high + 1e-9  # a mix of the two


def test_train_starts_from_the_tasks_own_defaults_and_options_win():
    from startcurriculum.cli import build_parser
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.options import config_from_args
    from startcurriculum.rl.config import TRPOConfig

    parser = build_parser()
    config = config_from_args(parser.parse_args(["train", "--task", "key-insertion", "--out", "r"]))
    assert (config.update_every, config.proposals) == (2, 1000)
    assert config.selector_options["delta"] == 0.03
    assert (config.trpo.batch_size, config.trpo.discount) == (50000, 0.998)
    given = parser.parse_args(
        ["train", "--task", "key-insertion", "--sg-delta", "0.1", "--batch-size", "500",
         "--out", "r"]
    )  # fmt: skip
    config = config_from_args(given)
    assert config.selector_options["delta"] == 0.1
    assert (config.trpo.batch_size, config.proposals) == (500, 1000)
    maze = config_from_args(parser.parse_args(["train", "--out", "r"]))
    assert (maze.selector_options["delta"], maze.proposals) == (1.0, 100)  # other tasks' own
    # the library gets the task's defaults too (defaults in one place): the same config as
    # the command line's, and a value given is kept even where it equals the library's
    library = TrainConfig(task="key-insertion", task_options={"starts": COUNT}).validate()
    cli = config_from_args(
        parser.parse_args(
            ["train", "--task", "key-insertion", "--starts", str(COUNT), "--out", "r"]
        )
    )
    assert library.to_dict() == cli.to_dict()
    assert library.selector_options["delta"] == 0.03
    assert (library.update_every, library.proposals, library.trpo.batch_size) == (2, 1000, 50000)
    given = TrainConfig(task="key-insertion", update_every=5, trpo=TRPOConfig(batch_size=3200))
    assert (given.update_every, given.trpo.batch_size, given.trpo.discount) == (5, 3200, 1.0)
    # a trpo block (config.json, a preset) fills what it leaves out from the task's learner
    block = TrainConfig.from_dict({"task": "key-insertion", "trpo": {"batch_size": 800}})
    assert (block.trpo.batch_size, block.trpo.discount, block.trpo.max_kl) == (800, 0.998, 5e-4)


def test_walks_restart_evenly_over_tip_heights_so_the_set_leaves_the_lock(monkeypatch):
    import startcurriculum.envs.key.key_starts as key_starts
    from startcurriculum.envs.key.key_insertion import site_positions

    def above_plate(states: np.ndarray) -> float:
        return float((site_positions(states)[:, 0, 2] >= -0.525).mean())

    # short walks, so that they restart often (as the 230,000 set's do)
    options = {"seed": 1, "walks": 50, "walk_length": 100, "in_lock_share": None}
    balanced, _ = key_starts.generate_starts(3000, **options)
    monkeypatch.setattr(
        key_starts, "_restart_rows", lambda band, n, rng: rng.integers(band.shape[0], size=n)
    )
    uniform, _ = key_starts.generate_starts(3000, **options)
    # restarting where most states already are keeps the walks in the lock (0.17 above the
    # plate here, against 0.53 with balanced restarts)
    assert above_plate(balanced) > 0.35
    assert above_plate(balanced) > 2 * above_plate(uniform)


def test_the_set_has_the_released_sets_share_of_states_in_the_lock(task):
    """At most ⌈0.307 · count⌉ states with the tip in the lock, as the authors' released set
    (70,569 of 230,000 below z = −0.55); the walks fill the rest above it."""
    import startcurriculum.envs.key.key_starts as key_starts

    states = task.start_space.states
    inside = key_starts.in_lock_mask(states)
    assert inside.sum() == int(np.ceil(key_starts.IN_LOCK_SHARE * COUNT))
    np.testing.assert_array_equal(inside, task.start_groups(states)["in_lock"])
    assert abs(key_starts.IN_LOCK_SHARE - 0.3068) < 1e-4


def test_the_task_demonstrates_its_insertion_for_demo_reverse(task, path):
    from startcurriculum.baselines import BASELINES
    from startcurriculum.envs.base import Demonstrating

    assert isinstance(task, Demonstrating)
    demo = task.demonstration()
    np.testing.assert_array_equal(demo, path[::-1])  # every configuration of it is feasible
    np.testing.assert_allclose(demo[-1], K.GOAL_QPOS)  # it ends at the goal
    assert K.site_positions(demo[:1])[0, 0, 2] > PLATE_TOP + 0.1  # and begins above the lock
    # demo-reverse takes it when the user gives none: the first window sits next to the goal
    from startcurriculum.registry import BuildContext

    context = BuildContext(
        space=task.start_space, seed=0, update_every=1, trpo=None, make_env=lambda: task,
        env=task,
    )  # fmt: skip
    generator = BASELINES.build("demo-reverse", {"window": 4}, context)
    np.testing.assert_array_equal(generator.window_states(), demo[-4:])
