"""Trains a policy for ``ballplate/BallPlate-v1`` with Stable-Baselines3 (SAC or PPO) on the
native vector environment, and writes it as a policy file a scene can name
(``controller.policy``), so the trained network flies on the host and on the M4.

    pip install stable-baselines3      # brings PyTorch; not needed by anything else here
    python crates/python/examples/train_sb3.py --algo ppo --out out/sb3     # 6 min on two cores

The actor is the policy law's shape: ``--hidden`` tanh units per layer (at most 16, at most
two hidden layers) and the two actions (SAC squashes them by tanh, PPO's mean is clipped as the
environment clips it); the critics keep SB3's default width. The untrained model is converted
before the first step (``ballplate.policy.from_sb3``), so a network the M4 cannot hold is
refused in one line before any time is spent on it.

The episodes are ``train_policy.py``'s: Figure 5's scene on the calibrated rig, each episode a
plant drawn from its 90 % intervals, a random start and random set-points, 20 s. The
environment is ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, stepped
in Rust; SB3 has its own vector API (same-step autoreset), so :class:`Sb3VecEnv` adapts it,
resetting the sub-environments whose episode ended in the same call (``reset_mask``).

Writes ``OUT/policy.json``, ``OUT/final.json`` (steps, wall time, the evaluation return and
Figure 5's ISE at the end), ``OUT/curve.csv`` (wall time, steps, the evaluation return of the
converted policy flown by the Rust law on fixed episodes, Figure 5's ISE on the calibrated rig)
and ``OUT/curve.png`` when matplotlib is there.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

import ballplate
from _training import RIG, RIG_NAME, SCENE, figure5_ise, rig_intervals, write_curve
from ballplate.env_v1 import BallPlateEnvV1
from ballplate.policy import from_sb3

# The episodes every evaluation flies (the same for every check and every run).
EVAL_SEEDS = list(range(1000, 1008))


class Sb3VecEnv(VecEnv):
    """``ballplate``'s vector env (Gymnasium 1.x, next-step autoreset) as an SB3 ``VecEnv``
    (same-step autoreset): a sub-environment whose episode ends is reset at once, its last
    observation in ``info["terminal_observation"]``, and ``info["TimeLimit.truncated"]`` says
    whether the episode ran out of time (so SAC bootstraps it) or lost the ball."""

    def __init__(self, venv) -> None:
        self.venv = venv  # before VecEnv's constructor, which reads render_mode through it
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = None

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        return obs

    def step_async(self, actions) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, _ = self.venv.step(self._actions)
        done = terminated | truncated
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        if done.any():
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            first, _ = self.venv.reset(options={"reset_mask": done})
            obs = np.where(done[:, None], first, obs)
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        raise AttributeError("the sub-environments are Rust's: their attributes are fixed")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError("the sub-environments are Rust's: call methods on the vector env")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]


class Curve(BaseCallback):
    """Every ``every`` steps: the actor converted to a policy file and flown by the Rust law
    on the evaluation episodes and on Figure 5's scene."""

    def __init__(self, out: Path, every: int, evaluator: BallPlateEnvV1, training: dict) -> None:
        super().__init__()
        self.out, self.every, self.evaluator, self.training = out, every, evaluator, training
        self.start = time.monotonic()
        self.rows: list[tuple] = []
        self.next = 0

    def check(self) -> tuple:
        path = from_sb3(self.model, self.out / "policy.json", self.training)
        returns, _ = self.evaluator.evaluate([path], EVAL_SEEDS)
        ise, done = figure5_ise(Path(path))
        row = (round(time.monotonic() - self.start, 1), self.num_timesteps,
               float(returns.mean()), ise, done)
        self.rows.append(row)
        print(f"{row[0]:7.1f} s  {row[1]:7d} steps  evaluation return {row[2]:7.1f}  "
              f"Figure 5 ISE {ise:8.1f} ({'completed' if done else 'ball lost'})", flush=True)
        return row

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            self.check()
            self.next += self.every
        return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    ap.add_argument("--steps", type=int, default=None,
                    help="environment steps over all envs (PPO 500 000, SAC 40 000)")
    ap.add_argument("--num-envs", type=int, default=2)
    ap.add_argument("--hidden", type=int, nargs="+", default=[16], help="tanh units per layer")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-every", type=int, default=None,
                    help="steps between checks (a tenth of --steps)")
    ap.add_argument("--out", type=Path, default=Path("out/sb3"))
    args = ap.parse_args()
    if args.steps is None:
        args.steps = {"ppo": 500_000, "sac": 40_000}[args.algo]
    if args.eval_every is None:
        args.eval_every = max(args.steps // 10, 1)
    args.out.mkdir(parents=True, exist_ok=True)
    # Networks this small gain nothing from PyTorch's threads: on two cores a second thread
    # made a SAC step three times slower (45 against 15 ms), and the env's threads want the cores.
    torch.set_num_threads(1)

    options = dict(scene=str(SCENE), plant=str(RIG), randomize=rig_intervals())
    venv = gym.make_vec(ballplate.ENV_ID, num_envs=args.num_envs,
                        vectorization_mode="vector_entry_point", **options)
    env = VecMonitor(Sb3VecEnv(venv))
    env.seed(args.seed)
    net = {"activation_fn": torch.nn.Tanh}
    if args.algo == "sac":
        net["net_arch"] = {"pi": args.hidden, "qf": [256, 256]}
        # One gradient step per transition, as SAC on one env takes.
        model = SAC("MlpPolicy", env, policy_kwargs=net, gradient_steps=-1, seed=args.seed,
                    verbose=0)
    else:
        net["net_arch"] = {"pi": args.hidden, "vf": [64, 64]}
        model = PPO("MlpPolicy", env, policy_kwargs=net, seed=args.seed, verbose=0)
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    training = {"settings": settings, "plant": RIG_NAME, "stable_baselines3": __import__(
        "stable_baselines3").__version__}
    # Refused here, before training, if the actor cannot fly.
    try:
        from_sb3(model, args.out / "policy.json", training)
    except ValueError as e:
        print(f"train_sb3.py: the actor cannot fly: {e}", file=sys.stderr)
        sys.exit(2)

    curve = Curve(args.out, args.eval_every, BallPlateEnvV1(**options), training)
    model.learn(total_timesteps=args.steps, callback=curve)
    training["steps"] = model.num_timesteps
    training["wall_time_s"] = round(time.monotonic() - curve.start, 1)
    wall, steps, ret, ise, done = curve.check()
    mpc3_ise, _ = figure5_ise(None)
    print(f"final: {steps} steps in {wall} s, evaluation return {ret:.1f}, Figure 5 ISE "
          f"{ise:.1f} ({'completed' if done else 'ball lost'}; MPC3 {mpc3_ise:.1f}) "
          f"-> {args.out / 'policy.json'}")
    write_curve(
        args.out, ["wall_s", "steps", "evaluation_return", "figure5_ise", "figure5_completed"],
        curve.rows,
        {"steps": steps, "wall_time_s": wall, "evaluation_return": ret, "figure5_ise": ise,
         "figure5_completed": done, "mpc3_figure5_ise": mpc3_ise},
        f"Stable-Baselines3 {args.algo.upper()} ({args.hidden} tanh units), seed {args.seed}",
        x=0, y=2, ise=3, mpc3_ise=mpc3_ise)


if __name__ == "__main__":
    main()
