#!/usr/bin/env python3
"""A learned policy against the paper's controllers, on the calibrated rig (not run in CI).

    pip install ./crates/python stable-baselines3 pandas
    nice -n 10 python crates/python/examples/sb3_policy.py --minutes 15 --out out/sb3

1. Trains a Stable-Baselines3 policy (PPO, or SAC with ``--algo sac``) on
   ``ballplate/BallPlate-v0`` over the paper's MPC3 scene (Figure 5's set-points), with the
   plant randomised at each reset — rolling resistance, the plate's level error on both axes,
   the servos' lag on both axes — over ranges that hold the calibrated rig's values without
   centring on them. The policy sees the env's default observation (filtered panel position,
   set-point, last action) stacked over the last four periods, so it can tell speed.
2. Runs it once on the calibrated rig (``--plant scenes/calibrated/paper_rig.toml``, no
   randomisation, seed 0), and the firmware's MPC3 and LQR2 on the same scene, plant and seed
   (``ballplate.run`` with ``controller.preset`` set): the same metrics (ISE, settling,
   overshoot, how the run ended) and a recording and table of each in ``--out``.

Training stops at ``--timesteps`` or after ``--minutes`` of wall time, whichever comes first.
The summary (``summary.json``, ``summary.md``) says what it reached and how long it took.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import gymnasium as gym
import numpy as np

import ballplate

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENE = ROOT / "scenes/paper/fig05_mpc3.toml"
RIG = ROOT / "scenes/calibrated/paper_rig.toml"

# Ranges around the calibrated rig (rolling resistance 0.0015, lean 0.46/0.61 mrad, lag
# 69/80 ms) and the default lab, drawn uniformly at each reset.
RANDOMIZE = {
    "plant.ball.rolling_resistance": (0.0, 0.003),
    "plant.plate.level_error_rad[0]": (-0.001, 0.001),
    "plant.plate.level_error_rad[1]": (-0.001, 0.001),
    "plant.servo.lag_s[0]": (0.02, 0.1),
    "plant.servo.lag_s[1]": (0.02, 0.1),
}
STACK = 4


def make_env(plant=None, randomize=None):
    """The env as the policy sees it: actions in [-1, 1], the last four observations."""
    env = gym.make(ballplate.ENV_ID, scene=str(SCENE), plant=plant, randomize=randomize)
    env = gym.wrappers.RescaleAction(env, np.float32(-1.0), np.float32(1.0))
    return gym.wrappers.FrameStackObservation(env, STACK)


def train(args):
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    class WallClock(BaseCallback):
        """Stops training after `minutes` of wall time."""

        def __init__(self, minutes):
            super().__init__()
            self.deadline = time.monotonic() + 60 * minutes

        def _on_step(self):
            return time.monotonic() < self.deadline

    # One thread for the network: the envs' physics wants the other core.
    torch.set_num_threads(1)
    venv = make_vec_env(lambda: make_env(randomize=RANDOMIZE), n_envs=args.n_envs, seed=args.seed)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=0.99)
    if args.algo == "ppo":
        model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, gae_lambda=0.95,
                    gamma=0.99, learning_rate=3e-4, ent_coef=0.0, seed=args.seed, verbose=0,
                    device="cpu")
    else:
        model = SAC("MlpPolicy", venv, learning_starts=2000, seed=args.seed, verbose=0,
                    device="cpu")
    started = time.monotonic()
    model.learn(total_timesteps=args.timesteps, callback=WallClock(args.minutes))
    return model, venv, time.monotonic() - started


def evaluate_policy(model, venv, out):
    """One episode of the policy on the calibrated rig, seed 0: its run's metrics."""
    env = make_env(plant=str(RIG))
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        norm = venv.normalize_obs(np.asarray(obs, np.float32)[None])
        action, _ = model.predict(norm, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action[0])
        done = terminated or truncated
    run = env.unwrapped.result()
    run.save(rrd=out / "policy.rrd", csv=out / "policy.csv")
    return run.metrics


def row(name, m):
    s = m["settling_s"]
    return {
        "controller": name,
        "end": m["end"],
        "duration_s": m["duration_s"],
        "ise_x": m["ise"]["x"],
        "ise_y": m["ise"]["y"],
        "ise_sum": m["ise"]["x"] + m["ise"]["y"],
        "settling_x_avg_s": s["x"]["avg"] if s["x"] else None,
        "settling_y_avg_s": s["y"]["avg"] if s["y"] else None,
        "overshoot_x_pct": m["overshoot_pct"]["x"],
        "overshoot_y_pct": m["overshoot_pct"]["y"],
    }


def markdown(rows, meta):
    cell = lambda v: "–" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))
    keys = list(rows[0])
    lines = [f"| {' | '.join(keys)} |", f"|{'---|' * len(keys)}"]
    lines += [f"| {' | '.join(cell(r[k]) for k in keys)} |" for r in rows]
    head = (f"{meta['algo'].upper()}: {meta['timesteps_done']} steps "
            f"({meta['timesteps_done'] * 0.05:.0f} s simulated) in {meta['train_wall_s']:.0f} s "
            f"of training, on {meta['n_envs']} envs; evaluated on {meta['plant']}, seed 0.")
    return head + "\n\n" + "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", choices=["ppo", "sac"], default="ppo")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--minutes", type=float, default=15.0, help="wall-time cap on training")
    p.add_argument("--n-envs", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/sb3"))
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    model, venv, wall = train(args)
    model.save(args.out / f"{args.algo}_policy")
    venv.save(args.out / "vecnormalize.pkl")
    rows = [row(f"{args.algo} policy", evaluate_policy(model, venv, args.out))]
    for preset in ["mpc3", "lqr2"]:
        r = ballplate.run(SCENE, seed=0, plant=RIG, set={"controller.preset": preset})
        r.save(rrd=args.out / f"{preset}.rrd", csv=args.out / f"{preset}.csv")
        rows.append(row(preset, r.metrics))
    meta = {"algo": args.algo, "timesteps_done": int(model.num_timesteps),
            "train_wall_s": wall, "n_envs": args.n_envs, "seed": args.seed,
            "scene": str(SCENE.relative_to(ROOT)), "plant": str(RIG.relative_to(ROOT)),
            "randomize": {k: list(v) for k, v in RANDOMIZE.items()}}
    (args.out / "summary.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    text = markdown(rows, meta)
    (args.out / "summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
