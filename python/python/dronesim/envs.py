"""Reinforcement-learning environments over any dronesim world.

`EnclosingEnv` (Gymnasium): one agent commands every robot's velocity.
`EnclosingParallelEnv` (PettingZoo `ParallelEnv`): one agent per robot.

Both take a world file path first (`EnclosingEnv("worlds/octahedron.ron")`),
so any world, integrator or rigid, with or without avoidance, becomes an
environment. The world runs in external mode: the actions are the velocity
commands (m/s) the robots' dynamics track, through the world's safety
filter (a world with `avoidance: Cbf(..)` filters them; `GainModulation`
needs a law with a gain and is refused). One environment step is one
control period of the world (`Simulation.step_control()`).

Reward (both environments; documented in docs/python.md):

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

from ._dronesim import Scenario, Simulation

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - the message is the point
    raise ImportError(
        "dronesim.envs needs gymnasium (and pettingzoo for EnclosingParallelEnv): pip install gymnasium pettingzoo"
    ) from e

__all__ = ["EnclosingEnv", "EnclosingParallelEnv", "CONVERGED_RATIO"]

#: gamma / gamma_0 below which an episode has converged (summary.json's
#: time_to_converge threshold).
CONVERGED_RATIO = 1e-6

_SEED_RANGE = 2**63


class _Episode:
    """One run of the world in external mode, and the reward bookkeeping
    both environments share."""

    def __init__(self, scenario: Scenario, seed: Optional[int], contact_penalty: float, terminate_on_contact: bool):
        self.sim = scenario.simulation(seed=seed, external=True)
        self.n = scenario.robot_count
        self.last_step = scenario.step_count
        self.contact_penalty = contact_penalty
        self.terminate_on_contact = terminate_on_contact
        self.gamma0 = self.sim.gamma()
        self.gamma = self.gamma0
        self.contacts = self._contact_counts()

    def _contact_counts(self) -> dict:
        c = self.sim.contacts()
        if c is None:
            return {}
        return {(p["a"], p["b"]): p["count"] for p in c["pairs"]}

    def advance(self, commands_world: np.ndarray):
        """Sets the commands, steps one control period; returns the team's
        gamma term, per-robot contact penalties, terminated, truncated."""
        self.sim.set_commands(commands_world)
        # The world's last state is reached after its last step: the run
        # ends there (the core records it at the next, non-advancing, step).
        more = self.sim.step_control() and self.sim.steps < self.last_step
        gamma = self.sim.gamma()
        scale = self.gamma0 if self.gamma0 > 0 else 1.0
        progress = (self.gamma - gamma) / scale
        self.gamma = gamma
        counts = self._contact_counts()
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
        ended_early = (not more) and self.sim.outcome != "completed"
        terminated = bool(converged or ended_early or (self.terminate_on_contact and new_contacts > 0))
        truncated = bool((not more) and not terminated)
        return progress, penalties, terminated, truncated

    def info(self) -> dict:
        return {"t": self.sim.t, "gamma": self.gamma, "gamma_0": self.gamma0, "outcome": self.sim.outcome}


def _reference(scenario: Scenario, sim: Simulation) -> np.ndarray:
    """The common frame's origin: the target, or the robots' centroid when
    the world has none."""
    target = sim.target()
    return target if target is not None else sim.positions().mean(axis=0)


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
        if render_mode is not None:
            raise ValueError(f"EnclosingEnv has no render modes (got {render_mode!r}); write_outputs() writes replay.html")
        self.scenario = Scenario.from_file(world)
        self.render_mode = None
        self.contact_penalty = float(contact_penalty)
        self.terminate_on_contact = bool(terminate_on_contact)
        n = self.scenario.robot_count
        limit = float(self.scenario.max_speed or max_speed)
        self.action_space = spaces.Box(-limit, limit, shape=(n, 3), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n, 3), dtype=np.float64)
        self._episode: Optional[_Episode] = None

    @property
    def simulation(self) -> Simulation:
        """The episode's simulation (report(), write_outputs(), state)."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode.sim

    def _observe(self) -> np.ndarray:
        sim = self._episode.sim
        return sim.positions() - _reference(self.scenario, sim)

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
        reward = float(progress - penalties.sum())
        return self._observe(), reward, terminated, truncated, self._episode.info()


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
            if render_mode is not None:
                raise ValueError(f"EnclosingParallelEnv has no render modes (got {render_mode!r})")
            self.render_mode = None
            self.scenario = Scenario.from_file(world)
            self.contact_penalty = float(contact_penalty)
            self.terminate_on_contact = bool(terminate_on_contact)
            self.n = self.scenario.robot_count
            self.possible_agents = [f"robot_{i}" for i in range(self.n)]
            self.agents: list[str] = []
            frames = self.scenario.robot_frames()
            self._frames = frames if frames is not None else np.broadcast_to(np.eye(3), (self.n, 3, 3))
            self._has_target = self.scenario.has_target
            rows = self.n - 1 + int(self._has_target)
            limit = float(self.scenario.max_speed or max_speed)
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
            return sim.positions() - _reference(self.scenario, sim)

        def close(self):
            self._episode = None

else:  # pragma: no cover

    class EnclosingParallelEnv:  # type: ignore[no-redef]
        def __init__(self, *args: Any, **kwargs: Any):
            raise ImportError("EnclosingParallelEnv needs pettingzoo: pip install pettingzoo")
