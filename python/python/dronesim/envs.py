"""Reinforcement-learning environments over any dronesim world.

`EnclosingEnv` (Gymnasium): one agent commands every robot's velocity.
`EnclosingVectorEnv` (Gymnasium `VectorEnv`): M copies of `EnclosingEnv`
stepped together in Rust (`dronesim.Batch`), autoreset in the same step
(or, with `autoreset_mode=AutoresetMode.NEXT_STEP`, in the next one).
`EnclosingParallelEnv` (PettingZoo `ParallelEnv`): one agent per robot.

Both take a world file path first (`EnclosingEnv("worlds/octahedron.ron")`),
so any world, integrator or rigid, with or without avoidance, becomes an
environment. The world runs in external mode: the actions are the velocity
commands (m/s) the robots' dynamics track, through the world's safety
filter (a world with `avoidance: Cbf(..)` filters them; `GainModulation`
needs a law with a gain and is refused). One environment step is one
control period of the world (`Simulation.step_control()`).

Reward (every environment; documented in docs/python.md):

    r_t = (gamma_{t-1} - gamma_t) / gamma_0  -  contact_penalty * c_t

gamma is the paper's formation cost (2) of the true positions at its
minimising rotation, gamma_0 its value at reset, and c_t the number of
contacts (encounters robot-robot or robot-target, as summary.json counts
them) that began during the step. Summed over an episode the first term is
(gamma_0 - gamma_T) / gamma_0, at most 1. In the parallel environment each
robot gets 1/N of the first term and the penalty of its own contacts (half
of a robot-robot contact each, all of a robot-target one), so the agents'
rewards add up to the Gymnasium reward.

An episode terminates on the first contact (`terminate_on_contact`, the
default), on convergence (gamma < 1e-6 gamma_0, the summary's threshold), or
when the run ends early (non-finite state, `stop_on_collision`); it is
truncated when the world's duration is reached.

`reset(seed=...)` seeds the environment (`super().reset(seed=seed)`) and
redraws the world's random starts (`robots: Random(..)`) from it; a world
that lists its start positions starts there every episode.
"""

from __future__ import annotations

import functools
from typing import Any, Optional

import numpy as np

from ._dronesim import Batch, Scenario, Simulation

try:
    import gymnasium as gym
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError as e:  # pragma: no cover - the message is the point
    raise ImportError(
        "dronesim.envs needs gymnasium (and pettingzoo for EnclosingParallelEnv): pip install gymnasium pettingzoo"
    ) from e

__all__ = ["EnclosingEnv", "EnclosingVectorEnv", "EnclosingParallelEnv", "CONVERGED_RATIO"]

#: gamma / gamma_0 below which an episode has converged (summary.json's
#: time_to_converge threshold).
CONVERGED_RATIO = 1e-6

_SEED_RANGE = 2**63


class _Settings:
    """What every environment takes besides the world (one place for the
    arguments, their checks and the action limit)."""

    def __init__(self, cls: str, world: str, contact_penalty: float, terminate_on_contact: bool, max_speed: float, render_mode: Optional[str]):
        if render_mode is not None:
            raise ValueError(f"{cls} has no render modes (got {render_mode!r}); write_outputs() writes replay.html")
        self.scenario = Scenario.from_file(world)
        self.contact_penalty = float(contact_penalty)
        self.terminate_on_contact = bool(terminate_on_contact)
        self.n = self.scenario.robot_count
        #: per-axis bound of the velocity commands (m/s)
        self.limit = float(self.scenario.max_speed or max_speed)

    def apply(self, env: Any) -> None:
        env.scenario = self.scenario
        env.render_mode = None
        env.contact_penalty = self.contact_penalty
        env.terminate_on_contact = self.terminate_on_contact


def _pair_counts(contacts: Optional[dict]) -> dict:
    """summary.json's `contacts` as {(a, b): count}."""
    if contacts is None:
        return {}
    return {(p["a"], p["b"]): p["count"] for p in contacts["pairs"]}


class _Score:
    """The reward and the ending of one episode, from gamma and the contact
    counts after each step: the one implementation every environment (the
    Gymnasium, PettingZoo and vector ones) uses."""

    def __init__(self, n: int, last_step: int, gamma0: float, counts: dict, contact_penalty: float, terminate_on_contact: bool):
        self.n = n
        self.last_step = last_step
        self.contact_penalty = contact_penalty
        self.terminate_on_contact = terminate_on_contact
        self.gamma0 = gamma0
        self.gamma = gamma0
        self.contacts = counts

    def update(self, finished: bool, steps: int, outcome: str, gamma: float, counts: dict):
        """The state after one control period (`finished`, physics `steps`
        taken, `outcome`, gamma, contact counts {(a, b): count}); returns
        the team's gamma term, per-robot contact penalties, terminated,
        truncated."""
        # The world's last state is reached after its last step: the run
        # ends there (the core records it at the next, non-advancing, step).
        more = (not finished) and steps < self.last_step
        scale = self.gamma0 if self.gamma0 > 0 else 1.0
        progress = (self.gamma - gamma) / scale
        self.gamma = gamma
        penalties = np.zeros(self.n)
        new_contacts = 0
        for (a, b), count in counts.items():
            new = count - self.contacts.get((a, b), 0)
            if new <= 0:
                continue
            new_contacts += new
            robots = [int(x[1:]) for x in (a, b) if x.startswith("r")]
            for i in robots:
                penalties[i] += self.contact_penalty * new / len(robots)
        self.contacts = counts
        converged = gamma < CONVERGED_RATIO * self.gamma0
        ended_early = (not more) and outcome != "completed"
        terminated = bool(converged or ended_early or (self.terminate_on_contact and new_contacts > 0))
        truncated = bool((not more) and not terminated)
        return progress, penalties, terminated, truncated

    def info(self, t: float, outcome: str) -> dict:
        return {"t": t, "gamma": self.gamma, "gamma_0": self.gamma0, "outcome": outcome}


def _team_reward(progress: float, penalties: np.ndarray) -> float:
    """The one-agent (Gymnasium) reward: the gamma term minus every penalty."""
    return float(progress - penalties.sum())


class _Episode:
    """One run of the world in external mode with its score."""

    def __init__(self, scenario: Scenario, seed: Optional[int], contact_penalty: float, terminate_on_contact: bool):
        self.sim = scenario.simulation(seed=seed, external=True)
        self.n = scenario.robot_count
        self.score = _Score(
            self.n, scenario.step_count, self.sim.gamma(), _pair_counts(self.sim.contacts()), contact_penalty, terminate_on_contact
        )

    @property
    def gamma0(self) -> float:
        return self.score.gamma0

    def advance(self, commands_world: np.ndarray):
        """Sets the commands, steps one control period; returns the team's
        gamma term, per-robot contact penalties, terminated, truncated."""
        sim = self.sim
        sim.set_commands(commands_world)
        sim.step_control()
        return self.score.update(sim.finished, sim.steps, sim.outcome, sim.gamma(), _pair_counts(sim.contacts()))

    def info(self) -> dict:
        return self.score.info(self.sim.t, self.sim.outcome)


def _relative(positions: np.ndarray, target: Optional[np.ndarray]) -> np.ndarray:
    """Positions (N, 3) in the common frame whose origin is the target, or
    the robots' centroid when the world has none (the one-agent
    observation)."""
    return positions - (target if target is not None else positions.mean(axis=0))


def _team_spaces(settings: _Settings):
    """The one-agent action and observation spaces: (N, 3) each."""
    n, limit = settings.n, settings.limit
    return (
        spaces.Box(-limit, limit, shape=(n, 3), dtype=np.float64),
        spaces.Box(-np.inf, np.inf, shape=(n, 3), dtype=np.float64),
    )


class EnclosingEnv(gym.Env):
    """One agent flying all N robots of a world.

    Observation: (N, 3) float64, each robot's position relative to the target
    (to the robots' centroid without a target), in the world frame (m).
    Action: (N, 3) float64 velocity commands in the world frame (m/s),
    within +-max_speed per axis (the world's controller max_speed, else the
    `max_speed` argument).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        world: str,
        *,
        contact_penalty: float = 1.0,
        terminate_on_contact: bool = True,
        max_speed: float = 2.0,
        render_mode: Optional[str] = None,
    ):
        settings = _Settings("EnclosingEnv", world, contact_penalty, terminate_on_contact, max_speed, render_mode)
        settings.apply(self)
        self.action_space, self.observation_space = _team_spaces(settings)
        self._episode: Optional[_Episode] = None

    @property
    def simulation(self) -> Simulation:
        """The episode's simulation (report(), write_outputs(), state)."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode.sim

    def _observe(self) -> np.ndarray:
        sim = self._episode.sim
        return _relative(sim.positions(), sim.target())

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        world_seed = int(self.np_random.integers(_SEED_RANGE))
        self._episode = _Episode(self.scenario, world_seed, self.contact_penalty, self.terminate_on_contact)
        return self._observe(), self._episode.info()

    def step(self, action):
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        progress, penalties, terminated, truncated = self._episode.advance(a)
        reward = _team_reward(progress, penalties)
        return self._observe(), reward, terminated, truncated, self._episode.info()


class EnclosingVectorEnv(VectorEnv):
    """`num_envs` copies of a world as one Gymnasium `VectorEnv`, stepped
    together in Rust (`dronesim.Batch`: one Python call advances every
    world one control period, in parallel, with the GIL released).

    Each sub-environment is an `EnclosingEnv` of the same world, bit for
    bit: the same spaces (`single_observation_space` and
    `single_action_space`, (N, 3) float64), reward, termination,
    truncation and info, and the same seeding (`reset(seed=s)` seeds
    sub-environment i with s + i, as `SyncVectorEnv` does; a list gives one
    seed each). Batched: observations (num_envs, N, 3), actions
    (num_envs, N, 3) float64 world-frame velocities (m/s, clipped to
    +-max_speed per axis like `EnclosingEnv`), rewards (num_envs,) float64,
    terminated and truncated (num_envs,) bool, infos Gymnasium's dict of
    arrays with `_key` masks.

    Autoreset (`autoreset_mode=`, `metadata["autoreset_mode"]`), as
    Gymnasium's `SyncVectorEnv` does it, bit for bit. A sub-environment
    whose episode ends draws its next world seed from its own generator.
    `AutoresetMode.SAME_STEP` (the default): it is reset in the `step` that
    ends the episode; the returned observation and info are the new
    episode's first, while the ending step's observation and info are in
    `infos["final_obs"]` and `infos["final_info"]` (masks
    `infos["_final_obs"]`, `infos["_final_info"]`), and its reward,
    terminated and truncated are the ending step's.
    `AutoresetMode.NEXT_STEP`: the ending step returns the episode's last
    observation and info; the next `step` resets it, ignoring its action
    (its row may hold anything), and returns the new episode's first
    observation and info with reward 0.0, terminated and truncated False.
    `reset(options={"reset_mask": mask})` resets only the
    sub-environments where the (num_envs,) bool mask is True (and cancels
    their pending NEXT_STEP reset).

    Actions must be a NumPy float64 array of shape (num_envs, N, 3) with
    finite values: anything else raises `dronesim.InputError` naming the
    problem (type, dtype, shape, or the world and robot of a NaN/inf),
    before any world moves.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self,
        world: str,
        num_envs: int,
        *,
        contact_penalty: float = 1.0,
        terminate_on_contact: bool = True,
        max_speed: float = 2.0,
        render_mode: Optional[str] = None,
        autoreset_mode: Any = AutoresetMode.SAME_STEP,
    ):
        settings = _Settings("EnclosingVectorEnv", world, contact_penalty, terminate_on_contact, max_speed, render_mode)
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"EnclosingVectorEnv: num_envs must be a positive int, got {num_envs!r}")
        try:
            mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP):
            raise ValueError(
                f"EnclosingVectorEnv: autoreset_mode must be AutoresetMode.SAME_STEP or NEXT_STEP, got {autoreset_mode!r}"
            )
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        settings.apply(self)
        self._settings = settings
        self.num_envs = int(num_envs)
        self.single_action_space, self.single_observation_space = _team_spaces(settings)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list = [None] * self.num_envs
        self._scores: list = [None] * self.num_envs
        self._batch: Optional[Batch] = None
        self._obs = np.zeros((self.num_envs, settings.n, 3))
        # NEXT_STEP: the sub-environments whose episode ended in the last step.
        self._pending = np.zeros(self.num_envs, dtype=np.bool_)

    @property
    def batch(self) -> Batch:
        """The `dronesim.Batch` the worlds run in (state of every member)."""
        if self._batch is None:
            raise RuntimeError("call reset() first")
        return self._batch

    def _world_seed(self, i: int, seed: Optional[int]) -> int:
        """Sub-environment i's next world seed, as `EnclosingEnv.reset`
        draws it (its generator reseeded when `seed` is given)."""
        if seed is not None:
            self._rngs[i], _ = seeding.np_random(seed)
        elif self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        return int(self._rngs[i].integers(_SEED_RANGE))

    def _start(self, indices: list, seeds: list) -> None:
        """New episodes for `indices`, from the sub-environments' seeds."""
        world_seeds = [self._world_seed(i, s) for i, s in zip(indices, seeds)]
        if self._batch is None:
            self._batch = Batch(self.scenario, world_seeds)
        else:
            self._batch.reset(indices, world_seeds)
        s = self._settings
        gammas = self._batch.gammas()
        for i in indices:
            self._scores[i] = _Score(
                s.n, self.scenario.step_count, float(gammas[i]), _pair_counts_of(self._batch, i), s.contact_penalty, s.terminate_on_contact
            )

    def _observe(self, i: int, positions: np.ndarray, targets: Optional[np.ndarray]) -> np.ndarray:
        return _relative(positions[i], None if targets is None else targets[i])

    def _info(self, i: int, times: np.ndarray, outcomes: list) -> dict:
        return self._scores[i].info(float(times[i]), outcomes[i])

    def reset(self, *, seed=None, options: Optional[dict] = None):
        """Resets every sub-environment (or those in `options["reset_mask"]`);
        `seed`: None, an int (sub-environment i gets seed + i) or a list of
        num_envs ints/None. Returns (observations, infos)."""
        m = self.num_envs
        if seed is None:
            seeds = [None] * m
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(m)]
        else:
            seeds = list(seed)
            if len(seeds) != m:
                raise ValueError(f"EnclosingVectorEnv.reset: {len(seeds)} seeds for num_envs={m}")
        mask = np.ones(m, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = options["reset_mask"]
            if not isinstance(mask, np.ndarray) or mask.shape != (m,) or mask.dtype != np.bool_:
                raise ValueError(f"EnclosingVectorEnv.reset: options['reset_mask'] must be a ({m},) bool NumPy array, got {mask!r}")
            if not mask.any():
                raise ValueError("EnclosingVectorEnv.reset: options['reset_mask'] resets nothing (no True value)")
            if self._batch is None and not mask.all():
                raise RuntimeError("EnclosingVectorEnv.reset: the first reset must reset every sub-environment")
        indices = [i for i in range(m) if mask[i]]
        self._start(indices, [seeds[i] for i in indices])
        self._pending[mask] = False
        b = self._batch
        positions, targets, times, outcomes = b.positions(), b.targets(), b.times(), b.outcomes()
        infos: dict = {}
        for i in indices:
            self._obs[i] = self._observe(i, positions, targets)
            infos = self._add_info(infos, self._info(i, times, outcomes), i)
        return self._obs.copy(), infos

    def step(self, actions):
        """Steps every sub-environment one control period with `actions`
        ((num_envs, N, 3) float64); returns (observations, rewards,
        terminated, truncated, infos), autoresetting as `autoreset_mode`
        says."""
        if self._batch is None:
            raise RuntimeError("call reset() before step()")
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._step_next(actions)
        b = self._batch
        b.step_control(actions, self._settings.limit)
        positions, targets, gammas = b.positions(), b.targets(), b.gammas()
        times, steps, finished, outcomes = b.times(), b.steps(), b.finished(), b.outcomes()
        m = self.num_envs
        rewards = np.zeros(m, dtype=np.float64)
        terminations = np.zeros(m, dtype=np.bool_)
        truncations = np.zeros(m, dtype=np.bool_)
        infos_of = [None] * m
        ended = []
        for i in range(m):
            progress, penalties, terminated, truncated = self._scores[i].update(
                finished[i], steps[i], outcomes[i], float(gammas[i]), _pair_counts_of(b, i)
            )
            rewards[i] = _team_reward(progress, penalties)
            terminations[i], truncations[i] = terminated, truncated
            self._obs[i] = self._observe(i, positions, targets)
            infos_of[i] = self._info(i, times, outcomes)
            if terminated or truncated:
                ended.append(i)
        finals = {i: (self._obs[i].copy(), infos_of[i]) for i in ended}
        if ended:
            self._start(ended, [None] * len(ended))
            positions, targets, times, outcomes = b.positions(), b.targets(), b.times(), b.outcomes()
        infos: dict = {}
        for i in range(m):
            if i in finals:
                final_obs, final_info = finals[i]
                infos = self._add_info(infos, {"final_obs": final_obs, "final_info": final_info}, i)
                self._obs[i] = self._observe(i, positions, targets)
                infos_of[i] = self._info(i, times, outcomes)
            infos = self._add_info(infos, infos_of[i], i)
        return self._obs.copy(), rewards, terminations, truncations, infos

    def _step_next(self, actions):
        """`step` in NEXT_STEP mode: the sub-environments whose episode
        ended in the last step start a new one (their actions ignored), the
        others step."""
        b = self._batch
        pending = self._pending.copy()
        if pending.any() and isinstance(actions, np.ndarray) and actions.dtype == np.float64 and actions.shape == self._obs.shape:
            # A resetting world's action is ignored: not validated either.
            actions = actions.copy()
            actions[pending] = 0.0
        # Every world steps (a resetting one is replaced right after).
        b.step_control(actions, self._settings.limit)
        restarted = [i for i in range(self.num_envs) if pending[i]]
        if restarted:
            self._start(restarted, [None] * len(restarted))
        positions, targets, gammas = b.positions(), b.targets(), b.gammas()
        times, steps, finished, outcomes = b.times(), b.steps(), b.finished(), b.outcomes()
        m = self.num_envs
        rewards = np.zeros(m, dtype=np.float64)
        terminations = np.zeros(m, dtype=np.bool_)
        truncations = np.zeros(m, dtype=np.bool_)
        infos: dict = {}
        for i in range(m):
            if not pending[i]:
                progress, penalties, terminated, truncated = self._scores[i].update(
                    finished[i], steps[i], outcomes[i], float(gammas[i]), _pair_counts_of(b, i)
                )
                rewards[i] = _team_reward(progress, penalties)
                terminations[i], truncations[i] = terminated, truncated
            self._obs[i] = self._observe(i, positions, targets)
            infos = self._add_info(infos, self._info(i, times, outcomes), i)
        self._pending = terminations | truncations
        return self._obs.copy(), rewards, terminations, truncations, infos

    def close_extras(self, **kwargs: Any) -> None:
        self._batch = None


def _pair_counts_of(batch: Batch, i: int) -> dict:
    """Member i's contact counts {(a, b): count} (as `_pair_counts`)."""
    return batch.contact_counts(i) or {}


try:
    from pettingzoo import ParallelEnv
except ImportError:  # pragma: no cover
    ParallelEnv = None


if ParallelEnv is not None:

    class EnclosingParallelEnv(ParallelEnv):
        """One agent per robot (`robot_0` ... `robot_{N-1}`).

        Observation of robot i: what the paper's robot measures, in its own
        frame (the world frame with `frames: Global`, P_i with `frames:
        Local`): the positions of the other robots relative to it, in index
        order, then the target's, as an (N - 1 + 1, 3) float64 array (N - 1
        rows without a target). Positions are the true ones (no sensing
        noise). Action: robot i's velocity command (3,) in its own frame
        (m/s), within +-max_speed per axis.
        """

        metadata = {"name": "dronesim_enclosing_v0", "render_modes": []}

        def __init__(
            self,
            world: str,
            *,
            contact_penalty: float = 1.0,
            terminate_on_contact: bool = True,
            max_speed: float = 2.0,
            render_mode: Optional[str] = None,
        ):
            settings = _Settings("EnclosingParallelEnv", world, contact_penalty, terminate_on_contact, max_speed, render_mode)
            settings.apply(self)
            self.n = settings.n
            self.possible_agents = [f"robot_{i}" for i in range(self.n)]
            self.agents: list[str] = []
            frames = self.scenario.robot_frames()
            self._frames = frames if frames is not None else np.broadcast_to(np.eye(3), (self.n, 3, 3))
            self._has_target = self.scenario.has_target
            rows = self.n - 1 + int(self._has_target)
            limit = settings.limit
            self._observation_spaces = {
                a: spaces.Box(-np.inf, np.inf, shape=(rows, 3), dtype=np.float64) for a in self.possible_agents
            }
            self._action_spaces = {
                a: spaces.Box(-limit, limit, shape=(3,), dtype=np.float64) for a in self.possible_agents
            }
            self._episode: Optional[_Episode] = None
            self._rng = np.random.default_rng()

        @functools.lru_cache(maxsize=None)
        def observation_space(self, agent: str):
            return self._observation_spaces[agent]

        @functools.lru_cache(maxsize=None)
        def action_space(self, agent: str):
            return self._action_spaces[agent]

        @property
        def simulation(self) -> Simulation:
            if self._episode is None:
                raise RuntimeError("call reset() first")
            return self._episode.sim

        def _observe(self) -> dict:
            sim = self._episode.sim
            q = sim.positions()
            target = sim.target()
            obs = {}
            for agent in self.agents:
                i = int(agent[6:])
                rel = np.delete(q, i, axis=0) - q[i]
                if target is not None:
                    rel = np.vstack([rel, (target - q[i])[None, :]])
                obs[agent] = rel @ self._frames[i].T
            return obs

        def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
            if seed is not None:
                self._rng = np.random.default_rng(seed)
            world_seed = int(self._rng.integers(_SEED_RANGE))
            self._episode = _Episode(self.scenario, world_seed, self.contact_penalty, self.terminate_on_contact)
            self.agents = list(self.possible_agents)
            return self._observe(), {a: self._episode.info() for a in self.agents}

        def step(self, actions: dict):
            if self._episode is None or not self.agents:
                raise RuntimeError("call reset() before step() (and again once every agent is done)")
            limit = self._action_spaces[self.possible_agents[0]].high
            u = np.zeros((self.n, 3))
            for agent, a in actions.items():
                i = int(agent[6:])
                local = np.clip(np.asarray(a, dtype=np.float64).reshape(3), -limit, limit)
                u[i] = self._frames[i].T @ local
            progress, penalties, terminated, truncated = self._episode.advance(u)
            agents = self.agents
            rewards = {a: float(progress / self.n - penalties[int(a[6:])]) for a in agents}
            terminations = {a: terminated for a in agents}
            truncations = {a: truncated for a in agents}
            info = self._episode.info()
            infos = {a: dict(info) for a in agents}
            observations = self._observe()
            if terminated or truncated:
                self.agents = []
            return observations, rewards, terminations, truncations, infos

        def state(self) -> np.ndarray:
            """The whole world: (N, 3) robot positions relative to the target
            (the robots' centroid without one), world frame (m)."""
            sim = self.simulation
            return _relative(sim.positions(), sim.target())

        def close(self):
            self._episode = None

else:  # pragma: no cover

    class EnclosingParallelEnv:  # type: ignore[no-redef]
        def __init__(self, *args: Any, **kwargs: Any):
            raise ImportError("EnclosingParallelEnv needs pettingzoo: pip install pettingzoo")
