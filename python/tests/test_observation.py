"""What a Python law is told: which fields of `Observation` are given (and
which are None) in a common frame, in local frames and with `comms`, and the
ages of a comms world's knowledge against the relay's timing worked out by
hand (docs/communication.md: sense, receive, expire, broadcast at each
control update; a message applied at the first update at or after its
arrival; a relayed entry stamped with its oldest measurement)."""

import math
import pathlib

import numpy as np
import pytest

import dronesim
from conftest import world

H = 0.01  # control period (s)
LS = 0.03  # sensing latency (s): every sensed entry is this old
L = 0.02  # radio latency per hop (s), no jitter, no loss
T = 0.05  # broadcast period (s), every robot at once from t = 0

# Four robots on a line 1 m apart; sensing and radio reach 1.5 m, so each
# robot senses and hears only its neighbours: robot 0 learns robot 2 over one
# relay (robot 1) and robot 3 over two.
LINE = f"""(
    name: "line_ages",
    duration: 0.4,
    dt: {H},
    control_rate: {1 / H},
    dynamics: Integrator,
    controller: (gain: 1.0),
    formation: Tetrahedron(radius: 1.0),
    target: Static((1.5, 4.0, 0.0)),
    robots: Positions([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), (3.0, 0.0, 0.0)]),
    robot_radius: 0.05,
    comms: (
        sensing_range: 1.5,
        sensing_latency: {LS},
        radio: Some((range: 1.5, loss: Bernoulli(0.0), latency: (fixed: {L}, jitter: 0.0), rate: {1 / T}, seed: 1)),
        relay: Flood(max_age: 1.0),
        law: Known,
    ),
)"""

Q = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])


class Record:
    """Flies nothing (the robots stay where they are) and keeps every
    observation."""

    def __init__(self, n):
        self.n = n
        self.seen = []

    def commands(self, obs):
        self.seen.append(obs)
        return np.zeros((self.n, 3))


def fly(scenario, n, updates=None):
    law = Record(n)
    sim = scenario.simulation(law=law)
    while sim.step_control():
        if updates is not None and len(law.seen) >= updates:
            break
    return law.seen


def last_delivered_broadcast(t):
    """The time of the latest broadcast whose messages have arrived by t
    (broadcasts at 0, T, 2T, ...; each arrives L later), or None."""
    k = math.floor((t - L) / T + 1e-9)
    return k * T if k >= 0 else None


def expected_age(t, hops):
    """How old robot i's entry of a robot `hops` away is at update t: a
    sensed neighbour's is LS; over a relay it is the age of the measurement
    the relayed chain started from: the neighbour sensed it (LS old) at the
    broadcast last delivered, which for two relays is the broadcast last
    delivered to that neighbour by then. NaN while nothing has arrived."""
    if hops == 0:
        return 0.0
    sent = t
    for _ in range(hops - 1):
        sent = last_delivered_broadcast(sent)
        if sent is None:
            return math.nan
    return LS + (t - sent)


def line():
    return dronesim.Scenario.from_str(LINE, path=str(pathlib.Path(world("line_ages.ron"))))


def test_comms_ages_follow_the_relay_timing():
    seen = fly(line(), 4)
    assert len(seen) == 40  # updates at 0, H, ..., 0.39 s
    checked_relayed = 0
    for u, obs in enumerate(seen):
        t = obs.t
        assert t == pytest.approx(u * H, abs=1e-12)
        assert obs.ages.shape == (4, 4) and obs.ages.dtype == np.float64
        for i in range(4):
            for j in range(4):
                want = expected_age(t, abs(i - j))
                got = obs.ages[i, j]
                if math.isnan(want):
                    assert math.isnan(got), (t, i, j, got)
                    assert np.all(np.isnan(obs.relative[i, j])), (t, i, j)
                else:
                    assert got == pytest.approx(want, abs=1e-9), (t, i, j, got, want)
                    # The robots do not move: what is known is exact.
                    assert np.allclose(obs.relative[i, j], Q[j] - Q[i], atol=1e-12), (t, i, j)
                    checked_relayed += abs(i - j) >= 2
        assert np.allclose(obs.target_ages, LS, atol=1e-12)
    # By hand: robot 0 first hears robot 2 at t = L (the broadcast at 0),
    # aged L + LS, which then grows by H per update until the next delivery
    # at T + L resets it to L + LS.
    by_t = {round(o.t / H): o for o in seen}
    assert math.isnan(by_t[1].ages[0, 2])
    assert by_t[2].ages[0, 2] == pytest.approx(L + LS)
    assert by_t[6].ages[0, 2] == pytest.approx(L + LS + 4 * H)
    assert by_t[7].ages[0, 2] == pytest.approx(L + LS)
    # Two relays: robot 3's position reached robot 1 with the broadcast at
    # 0 (by t = L), went on with robot 1's broadcast at T, arrived at T + L.
    assert math.isnan(by_t[6].ages[0, 3])
    assert by_t[7].ages[0, 3] == pytest.approx(T + L + LS)
    assert checked_relayed > 100


def test_which_fields_are_given_in_each_kind_of_world():
    # frames: Global, no comms: the common frame; every measurement fresh.
    obs = fly(dronesim.Scenario.from_file(world("octahedron.ron")), 6, updates=1)[0]
    for name in ("positions", "target", "rotation", "target_from", "target_ages"):
        assert getattr(obs, name) is not None, name
    assert obs.relative is None and obs.ages is None
    assert obs.positions.shape == (6, 3) and obs.rotation.shape == (3, 3)
    assert np.all(obs.target_ages == 0.0)
    # frames: Local, no comms: each robot's own view, all of it fresh.
    text = pathlib.Path(world("octahedron.ron")).read_text().replace("frames: Global", "frames: Local(seed: 3)")
    local = dronesim.Scenario.from_str(text, path=world("octahedron_local.ron"))
    obs = fly(local, 6, updates=1)[0]
    for name in ("positions", "target", "target_velocity", "rotation"):
        assert getattr(obs, name) is None, name
    assert obs.relative.shape == (6, 6, 3) and obs.ages.shape == (6, 6)
    assert np.all(obs.ages == 0.0) and np.all(obs.target_ages == 0.0)
    # comms (frames: Global): no common frame, what each robot knows.
    obs = fly(line(), 4, updates=1)[0]
    for name in ("positions", "target", "target_velocity", "rotation"):
        assert getattr(obs, name) is None, name
    assert obs.relative.shape == (4, 4, 3) and obs.ages.shape == (4, 4)
    assert obs.target_from.shape == (4, 3) and obs.target_ages.shape == (4,)
    # At t = 0 only the sensed neighbours are known.
    assert np.isnan(obs.ages[0, 2]) and obs.ages[0, 1] == pytest.approx(LS)
    # A comms world of the repository flies the same way.
    obs = fly(dronesim.Scenario.from_file(world("comms/octahedron_delay.ron")), 6, updates=1)[0]
    assert obs.positions is None and obs.rotation is None and obs.target is None
    assert np.allclose(obs.ages[~np.eye(6, dtype=bool)], 0.2) and np.all(np.diag(obs.ages) == 0.0)


def test_the_docstrings_say_which_fields_are_given():
    doc = dronesim.Observation.__doc__
    assert "comms" in doc and "ages" in doc and "relative" in doc
    assert "comms" in dronesim.Observation.positions.__doc__
    assert "NaN" in dronesim.Observation.ages.__doc__
