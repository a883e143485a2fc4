"""EnclosingVectorEnv: M worlds stepped in one Rust call are, bit for bit, M
EnclosingEnv instances stepped alone with the same seeds and actions, through
terminations, truncations and the same-step autoreset; bad actions raise
before any world moves; Gymnasium's own vector machinery agrees with it.

Gymnasium 1.4 has no checker for vector environments: `check_env` refuses
anything that is not a `gymnasium.Env`, and `gymnasium.utils.env_match.
check_environments_match` compares terminations with `==` and `assert`, so it
applies to a vector env of one sub-environment only (used below, M = 1).
"""

import pathlib

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.utils.env_match import check_environments_match  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

import dronesim  # noqa: E402
from conftest import ROOT  # noqa: E402
from dronesim.envs import EnclosingEnv, EnclosingVectorEnv  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
RANDOM = HERE / "worlds" / "random_starts.ron"


@pytest.fixture(scope="module")
def worlds(tmp_path_factory):
    """Short episodes (an autoreset within a few dozen steps): the integrator
    world with random starts (2 s -> 1 s, 20 env steps), with and without its
    CBF filter, and the same world without CBF on rigid Crazyflies (dt 2 ms,
    control at 50 Hz, 1.5 s = 75 env steps, starts in a
    2.4 m box)."""
    d = tmp_path_factory.mktemp("vec_worlds")
    text = RANDOM.read_text()
    cbf = d / "integrator_cbf.ron"
    cbf.write_text(text.replace("duration: 2.0", "duration: 1.0"))
    # Without the CBF filter, so that driving robots at each other makes contacts.
    text = text.replace("avoidance: Cbf(),", "")
    integrator = d / "integrator.ron"
    integrator.write_text(text.replace("duration: 2.0", "duration: 1.0"))
    rigid = d / "rigid.ron"
    rigid.write_text(
        text.replace("duration: 2.0", "duration: 1.5")
        .replace("dt: 0.01", "dt: 0.002")
        .replace("control_rate: 20.0", f'control_rate: 50.0, dynamics: Rigid(vehicle: "{ROOT}/vehicles/crazyflie.ron")')
        .replace("robot_radius: 0.05,", "")
        .replace("half_extent: (3.0, 3.0, 3.0)", "half_extent: (1.2, 1.2, 1.2)")
    )
    return {"integrator": str(integrator), "integrator_cbf": str(cbf), "rigid": str(rigid)}


def bits(x) -> bytes:
    return np.ascontiguousarray(x).tobytes()


def policy(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random commands up to 1.5 max_speed (the env clips them), and in world
    0 robots 0 and 1 driven at each other (a contact, so a termination)."""
    a = rng.uniform(-3.0, 3.0, size=obs.shape)
    d = obs[0, 1] - obs[0, 0]
    a[0, 0] = 2.0 * d / np.linalg.norm(d)
    a[0, 1] = -a[0, 0]
    return a


def fly_alone(path: str, m: int, seed: int, actions: list):
    """The reference: m EnclosingEnv, env i reset with seed + i, stepped with
    actions[k][i], reset (seed None) right after an episode ends; per step
    the observations, rewards, terminated, truncated, the ended episodes'
    final observations and infos, the next observations and the positions."""
    envs = [EnclosingEnv(path) for _ in range(m)]
    first = [env.reset(seed=seed + i) for i, env in enumerate(envs)]
    out = []
    for a in actions:
        row = {"obs": [], "reward": [], "terminated": [], "truncated": [], "final": {}, "info": [], "positions": []}
        for i, env in enumerate(envs):
            obs, r, term, trunc, info = env.step(a[i])
            row["reward"].append(r)
            row["terminated"].append(term)
            row["truncated"].append(trunc)
            if term or trunc:
                row["final"][i] = (obs, info)
                obs, info = env.reset()
            row["obs"].append(obs)
            row["info"].append(info)
            row["positions"].append(env.simulation.positions())
        out.append(row)
    return first, out


@pytest.mark.parametrize("kind", ["integrator", "rigid"])
def test_vector_env_is_m_enclosing_envs_bit_for_bit_through_autoresets(worlds, kind):
    path, m, seed = worlds[kind], 4, 11
    venv = EnclosingVectorEnv(path, m)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, infos = venv.reset(seed=seed)
    rng = np.random.default_rng(5)
    steps = 45 if kind == "integrator" else 110
    actions, rows = [], []
    for k in range(steps):
        a = policy(obs, rng)
        actions.append(a)
        obs, rewards, terminated, truncated, infos = venv.step(a)
        rows.append((obs, rewards, terminated, truncated, infos, venv.batch.positions()))
    first, alone = fly_alone(path, m, seed, actions)
    # The starts: seeds seed + i, distinct random starts per world.
    venv2 = EnclosingVectorEnv(path, m)
    obs0, _ = venv2.reset(seed=seed)
    assert bits(obs0) == bits(np.stack([o for o, _ in first]))
    assert len({bits(o) for o in obs0}) == m
    ended = {"terminated": 0, "truncated": 0}
    for k, ((obs, rewards, terminated, truncated, infos, positions), ref) in enumerate(zip(rows, alone)):
        assert bits(obs) == bits(np.stack(ref["obs"])), f"step {k}"
        assert bits(positions) == bits(np.stack(ref["positions"])), f"step {k}"
        assert rewards.dtype == np.float64 and bits(rewards) == bits(np.array(ref["reward"])), f"step {k}"
        assert terminated.tolist() == ref["terminated"] and truncated.tolist() == ref["truncated"], f"step {k}"
        ended["terminated"] += int(terminated.sum())
        ended["truncated"] += int(truncated.sum())
        for key in ("t", "gamma", "gamma_0", "outcome"):
            assert infos[key].tolist() == [inf[key] for inf in ref["info"]], f"step {k} {key}"
        if ref["final"]:
            mask = [i in ref["final"] for i in range(m)]
            assert infos["_final_obs"].tolist() == mask and infos["_final_info"].tolist() == mask
            for i, (final_obs, final_info) in ref["final"].items():
                assert bits(infos["final_obs"][i]) == bits(final_obs), f"step {k} world {i}"
                for key, value in final_info.items():
                    assert infos["final_info"][key][i] == value, f"step {k} world {i} {key}"
        else:
            assert "final_obs" not in infos
    # The run went through both kinds of ending (and so through autoresets).
    assert ended["terminated"] >= 1 and ended["truncated"] >= 1, ended


def test_vector_env_equals_gymnasiums_sync_vector_env_same_step(worlds):
    path, m = worlds["integrator_cbf"], 3
    ours = EnclosingVectorEnv(path, m)
    theirs = SyncVectorEnv([lambda: EnclosingEnv(path) for _ in range(m)], autoreset_mode=AutoresetMode.SAME_STEP)
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.single_action_space == theirs.single_action_space
    assert ours.observation_space == theirs.observation_space and ours.action_space == theirs.action_space
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"]
    a_obs, a_info = ours.reset(seed=[3, None, 8])
    b_obs, b_info = theirs.reset(seed=[3, None, 8])
    # World 1 is unseeded (random): equal starts only where seeded.
    assert bits(a_obs[0]) == bits(b_obs[0]) and bits(a_obs[2]) == bits(b_obs[2])
    a_obs, a_info = ours.reset(seed=21)
    b_obs, b_info = theirs.reset(seed=21)
    assert data_equivalence(a_info, b_info, exact=True) and bits(a_obs) == bits(b_obs)
    ours.action_space.seed(2)
    resets = 0
    for k in range(50):
        a = ours.action_space.sample()
        ra, rb = ours.step(a), theirs.step(a)
        for x, y in zip(ra[:4], rb[:4]):
            assert x.dtype == y.dtype and bits(x) == bits(y), k
        assert data_equivalence(ra[4], rb[4], exact=True), k
        resets += int("final_obs" in ra[4])
    assert resets >= 1
    # A partial reset (reset_mask) resets only the masked worlds.
    mask = np.array([False, True, False])
    a_obs, a_info = ours.reset(seed=40, options={"reset_mask": mask})
    b_obs, b_info = theirs.reset(seed=40, options={"reset_mask": mask.copy()})
    assert bits(a_obs) == bits(b_obs) and data_equivalence(a_info, b_info, exact=True)
    assert a_info["_t"].tolist() == [False, True, False]
    ra, rb = ours.step(np.zeros((m, 6, 3))), theirs.step(np.zeros((m, 6, 3)))
    assert all(bits(x) == bits(y) for x, y in zip(ra[:4], rb[:4]))
    ours.close()
    theirs.close()


@pytest.mark.parametrize("kind", ["integrator", "rigid"])
def test_vector_env_equals_gymnasiums_sync_vector_env_next_step(worlds, kind):
    """AutoresetMode.NEXT_STEP against SyncVectorEnv(autoreset_mode=NEXT_STEP)
    of EnclosingEnv, bit for bit through terminations (world 0's robots 0
    and 1 driven at each other) and truncations: the ending step returns the
    episode's last observation, the next step the new episode's first with
    reward 0 (its action ignored: a NaN row there is accepted, as
    SyncVectorEnv ignores it), and a reset_mask reset cancels a pending
    autoreset."""
    path, m = worlds[kind], 3
    ours = EnclosingVectorEnv(path, m, autoreset_mode=AutoresetMode.NEXT_STEP)
    theirs = SyncVectorEnv([lambda: EnclosingEnv(path) for _ in range(m)], autoreset_mode=AutoresetMode.NEXT_STEP)
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    a_obs, a_info = ours.reset(seed=13)
    b_obs, b_info = theirs.reset(seed=13)
    assert bits(a_obs) == bits(b_obs) and data_equivalence(a_info, b_info, exact=True)
    rng = np.random.default_rng(9)
    obs = a_obs
    ended_prev = np.zeros(m, dtype=np.bool_)
    restarts = {"terminated": 0, "truncated": 0}
    last_end = None
    steps = 50 if kind == "integrator" else 170
    for k in range(steps):
        a = policy(obs, rng)
        if ended_prev.any():
            a[np.argmax(ended_prev)] = np.nan
        ra, rb = ours.step(a), theirs.step(a.copy())
        for x, y in zip(ra[:4], rb[:4]):
            assert x.dtype == y.dtype and x.shape == y.shape and bits(x) == bits(y), k
        assert data_equivalence(ra[4], rb[4], exact=True), k
        assert "final_obs" not in ra[4]
        obs, rewards, terminated, truncated, infos = ra
        # A world that ended last step starts over now: reward 0, t = 0.
        for i in np.flatnonzero(ended_prev):
            assert rewards[i] == 0.0 and not terminated[i] and not truncated[i], (k, i)
            assert infos["t"][i] == 0.0, (k, i)
        restarts["terminated"] += int(terminated.sum())
        restarts["truncated"] += int(truncated.sum())
        ended_prev = terminated | truncated
        if ended_prev.any():
            last_end = k
    assert restarts["terminated"] >= 1 and restarts["truncated"] >= 1, restarts
    assert last_end is not None
    # Run until a step ends an episode, then reset that world by mask: its
    # pending autoreset is cancelled in both, and the next step steps it.
    for k in range(200):
        a = policy(obs, rng)
        ra, rb = ours.step(a), theirs.step(a.copy())
        assert all(bits(x) == bits(y) for x, y in zip(ra[:4], rb[:4])) and data_equivalence(ra[4], rb[4], exact=True)
        obs = ra[0]
        if (ra[2] | ra[3]).any():
            break
    mask = ra[2] | ra[3]
    assert mask.any()
    a_obs, a_info = ours.reset(seed=50, options={"reset_mask": mask})
    b_obs, b_info = theirs.reset(seed=50, options={"reset_mask": mask.copy()})
    assert bits(a_obs) == bits(b_obs) and data_equivalence(a_info, b_info, exact=True)
    a = np.zeros((m, 6, 3))
    ra, rb = ours.step(a), theirs.step(a.copy())
    assert all(bits(x) == bits(y) for x, y in zip(ra[:4], rb[:4])) and data_equivalence(ra[4], rb[4], exact=True)
    assert np.all(ra[4]["t"][mask] > 0.0), "the masked worlds stepped (no second reset)"
    ours.close()
    theirs.close()


def test_an_unsupported_autoreset_mode_is_refused(worlds):
    with pytest.raises(ValueError, match="SAME_STEP or NEXT_STEP"):
        EnclosingVectorEnv(worlds["integrator"], 2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError, match="SAME_STEP or NEXT_STEP"):
        EnclosingVectorEnv(worlds["integrator"], 2, autoreset_mode="sometimes")
    assert EnclosingVectorEnv(worlds["integrator"], 2, autoreset_mode="NextStep").metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP


def test_gymnasiums_check_environments_match_one_world(worlds):
    # Gymnasium's own equivalence checker (random actions from the action
    # space, 60 steps, so through an autoreset), against SyncVectorEnv.
    for path in (worlds["integrator_cbf"], worlds["rigid"]):
        ours = EnclosingVectorEnv(path, 1)
        theirs = SyncVectorEnv([lambda: EnclosingEnv(path)], autoreset_mode=AutoresetMode.SAME_STEP)
        check_environments_match(ours, theirs, num_steps=60, seed=7)


def test_gymnasium_check_env_does_not_take_a_vector_env(worlds):
    # What the module docstring says: there is no vector checker to run.
    from gymnasium.utils.env_checker import check_env

    with pytest.raises(TypeError):
        check_env(EnclosingVectorEnv(worlds["integrator"], 2))


@pytest.mark.parametrize(
    "bad, says",
    [
        (lambda m: [[[0.0] * 3] * 6] * m, "must be a NumPy array of shape ({m}, 6, 3) and dtype float64, got a list"),
        (lambda m: np.zeros((m, 6, 3), dtype=np.float32), "must have dtype float64, got float32"),
        (lambda m: np.zeros((m, 6, 3), dtype=np.int64), "must have dtype float64, got int64"),
        (lambda m: np.zeros((m, 6)), "must have shape ({m}, 6, 3), one (n, 3) block per world, got [{m}, 6]"),
        (lambda m: np.zeros((m + 1, 6, 3)), "must have shape ({m}, 6, 3), one (n, 3) block per world, got [{mm}, 6, 3]"),
        (lambda m: np.zeros((m, 5, 3)), "got [{m}, 5, 3]"),
        (lambda m: _with(np.zeros((m, 6, 3)), (1, 2, 0), np.nan), "world 1, robot 2 is not finite (NaN, 0, 0)"),
        (lambda m: _with(np.zeros((m, 6, 3)), (2, 5, 1), np.inf), "world 2, robot 5 is not finite (0, inf, 0)"),
    ],
)
def test_bad_actions_raise_naming_the_problem_and_move_nothing(worlds, bad, says):
    m = 3
    venv = EnclosingVectorEnv(worlds["integrator"], m)
    obs, _ = venv.reset(seed=1)
    before = venv.batch.times().copy(), bits(venv.batch.positions())
    with pytest.raises(dronesim.InputError) as e:
        venv.step(bad(m))
    assert says.format(m=m, mm=m + 1) in str(e.value)
    assert "help:" in str(e.value)
    assert bits(venv.batch.times()) == bits(before[0]) and bits(venv.batch.positions()) == before[1]
    # Still usable: a good step then works and moves the worlds.
    obs2, rewards, *_ = venv.step(np.zeros((m, 6, 3)))
    assert rewards.shape == (m,) and (venv.batch.times() > before[0]).all()


def _with(a, index, value):
    a[index] = value
    return a


def test_step_before_reset_and_bad_arguments_raise(worlds):
    venv = EnclosingVectorEnv(worlds["integrator"], 2)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 6, 3)))
    with pytest.raises(ValueError, match="num_envs"):
        EnclosingVectorEnv(worlds["integrator"], 0)
    with pytest.raises(ValueError, match="3 seeds"):
        venv.reset(seed=[1, 2, 3][:2] + [4])
    with pytest.raises(dronesim.InputError):
        EnclosingVectorEnv(str(HERE / "worlds" / "no_such_world.ron"), 2)


def test_a_world_without_target_observes_from_each_worlds_centroid():
    # worlds/formation_only.ron (target: None, local frames): the observation
    # is each world's positions relative to its own robots' centroid, bit for
    # bit EnclosingEnv's, over 30 random steps.
    path = str(ROOT / "worlds" / "formation_only.ron")
    m = 3
    venv = EnclosingVectorEnv(path, m)
    obs, _ = venv.reset(seed=0)
    assert venv.batch.targets() is None
    envs = [EnclosingEnv(path) for _ in range(m)]
    assert bits(obs) == bits(np.stack([e.reset(seed=i)[0] for i, e in enumerate(envs)]))
    rng = np.random.default_rng(0)
    for k in range(30):
        a = rng.uniform(-1.0, 1.0, size=obs.shape)
        obs, rewards, *_ = venv.step(a)
        ref = [e.step(a[i]) for i, e in enumerate(envs)]
        assert bits(obs) == bits(np.stack([r[0] for r in ref])), k
        assert bits(rewards) == bits(np.array([r[1] for r in ref])), k
        assert np.abs(obs.mean(axis=1)).max() < 1e-12
