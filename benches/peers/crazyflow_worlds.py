"""crazyflow's "N worlds x 1 drone" layout, for benches/batch.rs's 1-drone rows.

Pinned (benches/peers/requirements.txt): crazyflow 0.4.0, jax/jaxlib 0.10.1,
mujoco 4.2.0, numpy 2.4.6, CPU only. M worlds of one Crazyflie each, physics
at 1 kHz (freq=1000), state control at 100 Hz holding the start (a hover, as
dronesim's 1-drone worlds), 20 warm-up steps (JIT compilation excluded),
then 200 timed physics steps of every world. Prints world-steps per wall
second and per CPU second of the process (all threads), one line per M.

    python benches/peers/crazyflow_worlds.py 1 16 256 1024
"""
import sys
import time

import jax
import numpy as np
from crazyflow.control import Control
from crazyflow.sim import Sim

WARM, STEPS = 20, 200


def run(m: int) -> None:
    sim = Sim(n_worlds=m, n_drones=1, control=Control.state, freq=1000, state_freq=100, device="cpu")
    sim.reset()
    cmd = np.zeros((m, 1, 16))
    cmd[..., 2] = 1.0  # hold 1 m altitude
    cmd[..., 12] = 1.0  # level (qw)
    sim.state_control(cmd)
    for _ in range(WARM // 10):  # the same n_steps as timed: it is a JIT constant
        sim.step(10)
    jax.block_until_ready(sim.data)
    w, c = time.perf_counter(), time.process_time()
    for _ in range(STEPS // 10):
        sim.step(10)
    jax.block_until_ready(sim.data)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    ws = m * STEPS
    print(f"crazyflow 1-drone worlds, M = {m:4d}: {ws / wall:9.0f} world-steps/s wall, {ws / cpu:9.0f} per CPU-s")


if __name__ == "__main__":
    for m in [int(a) for a in sys.argv[1:]] or [1, 16, 256, 1024]:
        run(m)
