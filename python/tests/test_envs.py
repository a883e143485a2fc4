"""The environments pass their ecosystems' own checkers, and their rewards,
endings and seeding do what the module documents."""

import pathlib
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pettingzoo = pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from conftest import world  # noqa: E402
from dronesim.envs import EnclosingEnv, EnclosingParallelEnv  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
RANDOM = str(HERE / "worlds" / "random_starts.ron")
SWAP_CBF = str(HERE / "worlds" / "swap_rigid_cbf.ron")


@pytest.mark.parametrize("path", [world("octahedron.ron"), RANDOM, SWAP_CBF])
def test_gymnasium_check_env(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # infinite observation bounds only warn
        check_env(EnclosingEnv(path), skip_render_check=True)


@pytest.mark.parametrize("path", [world("octahedron.ron"), RANDOM, SWAP_CBF])
def test_pettingzoo_parallel_api_test(path):
    parallel_api_test(EnclosingParallelEnv(path), num_cycles=1000)


@pytest.mark.parametrize("path", [world("octahedron.ron"), RANDOM])
def test_pettingzoo_parallel_seed_test(path):
    parallel_seed_test(lambda: EnclosingParallelEnv(path))


def test_reset_seed_redraws_random_starts_reproducibly():
    env = EnclosingEnv(RANDOM)
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=1)
    c, _ = env.reset(seed=2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_the_built_in_law_through_the_env_earns_the_whole_gamma_decrease():
    # Feeding the env the paper's law (computed from its observation, the
    # positions relative to the target): gamma falls to below 1e-6 gamma_0,
    # the episode terminates on convergence, and the summed reward is
    # (gamma_0 - gamma_T) / gamma_0, within 1e-6 of 1.
    env = EnclosingEnv(world("octahedron.ron"))
    obs, info = env.reset(seed=0)
    offsets = env.scenario.offsets()
    total, steps = 0.0, 0
    while True:
        # Static target, robots near the formation: R stays the identity to
        # the precision needed here (Prop. 1), u_i = K (c_i - (q_i - q_N)).
        obs, r, terminated, truncated, info = env.step(offsets - obs)
        total += r
        steps += 1
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["gamma"] < 1e-6 * info["gamma_0"]
    assert total == pytest.approx(1.0 - info["gamma"] / info["gamma_0"], abs=1e-12)
    assert total == pytest.approx(1.0, abs=1e-6)


def test_a_contact_terminates_and_is_penalised():
    # Two robots driven straight at each other.
    env = EnclosingEnv(world("octahedron.ron"), contact_penalty=5.0)
    obs, _ = env.reset(seed=0)
    q = env.simulation.positions()
    u = np.zeros((6, 3))
    d = q[1] - q[0]
    u[0] = 2.0 * d / np.linalg.norm(d)
    u[1] = -u[0]
    rewards = []
    while True:
        obs, r, terminated, truncated, info = env.step(u)
        rewards.append(r)
        if terminated or truncated:
            break
    assert terminated
    contacts = env.simulation.contacts()
    assert contacts["robot_robot"] == 1
    assert rewards[-1] < -4.0  # the penalty, not the (small) gamma change


def test_parallel_rewards_add_up_to_the_gymnasium_reward():
    single = EnclosingEnv(world("octahedron.ron"))
    multi = EnclosingParallelEnv(world("octahedron.ron"))
    single.reset(seed=0)
    multi.reset(seed=0)
    rng = np.random.default_rng(4)
    for _ in range(50):
        u = rng.uniform(-1.0, 1.0, size=(6, 3))
        _, r, *_ = single.step(u)
        _, rewards, *_ = multi.step({f"robot_{i}": u[i] for i in range(6)})
        assert sum(rewards.values()) == pytest.approx(r, abs=1e-15)


def test_parallel_observations_are_each_robots_measurements():
    env = EnclosingParallelEnv(world("octahedron.ron"))
    obs, _ = env.reset(seed=0)
    q = env.simulation.positions()
    target = np.array([2.0, 1.0, 0.0])
    assert obs["robot_2"].shape == (6, 3)
    assert np.array_equal(obs["robot_2"][:5], np.delete(q, 2, axis=0) - q[2])
    assert np.array_equal(obs["robot_2"][5], target - q[2])


def test_a_world_ending_at_its_duration_truncates():
    text = pathlib.Path(world("octahedron.ron")).read_text().replace("duration: 10.0", "duration: 0.05")
    path = HERE / "worlds" / "_short.ron"
    env = None
    try:
        path.write_text(text)
        env = EnclosingEnv(str(path))
        env.reset(seed=0)
        n = 0
        while True:
            _, _, terminated, truncated, info = env.step(np.zeros((6, 3)))
            n += 1
            if terminated or truncated:
                break
        assert truncated and not terminated and n == 50
    finally:
        path.unlink(missing_ok=True)


def test_a_robot_robot_contact_costs_each_robot_half_the_penalty():
    env = EnclosingParallelEnv(world("octahedron.ron"), contact_penalty=4.0)
    env.reset(seed=0)
    q = env.simulation.positions()
    d = (q[1] - q[0]) / np.linalg.norm(q[1] - q[0])
    actions = {f"robot_{i}": np.zeros(3) for i in range(6)}
    actions["robot_0"], actions["robot_1"] = 2.0 * d, -2.0 * d
    while True:
        gamma_before = env.simulation.gamma()
        gamma0 = env._episode.gamma0
        _, rewards, terminations, truncations, _ = env.step(actions)
        if any(terminations.values()) or any(truncations.values()):
            break
    share = (gamma_before - env.simulation.gamma()) / gamma0 / 6
    assert env.simulation.contacts()["robot_robot"] == 1
    assert rewards["robot_0"] == pytest.approx(share - 2.0, abs=1e-12)
    assert rewards["robot_1"] == pytest.approx(share - 2.0, abs=1e-12)
    for i in range(2, 6):
        assert rewards[f"robot_{i}"] == pytest.approx(share, abs=1e-12)
    assert env.agents == []


def test_gymnasiums_sync_vector_env_runs_the_env():
    path = world("octahedron.ron")
    envs = gym.vector.SyncVectorEnv([lambda: EnclosingEnv(path) for _ in range(3)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 6, 3)
    obs, rewards, terminated, truncated, _ = envs.step(np.zeros((3, 6, 3)))
    assert rewards.shape == (3,) and not terminated.any()
    envs.close()
