"""Drive a polyworld robot with the keyboard: ``python -m polyworld.view.play [ENV_ID]``.

A pygame window (``render_mode="human"``) shows the world, the robot with its
heading, the goal, the trail, the GJK witness segments and a HUD.  Keys, held down:

=====================  ===========================  ==========================
key                    holonomic robot              unicycle robot
=====================  ===========================  ==========================
Up / W                 forward                      forward
Down / S               backward                     backward
Left / A               strafe left                  turn left
Right / D              strafe right                 turn right
Q / E                  turn left / right            turn left / right
=====================  ===========================  ==========================

``R`` starts a new episode, ``Esc`` (or closing the window) quits.  Discrete IDs map
the keys to the nearest entry of :data:`polyworld.sim.motion.DISCRETE_ACTIONS`.
An episode that ends (goal reached, collision with ``terminate_on_collision``, time
limit) prints its outcome and a new one starts.

Examples
--------
``python -m polyworld.view.play polyworld/NavigateUnicycle-v0 --seed 3``
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

__all__ = ["Player", "key_action", "main"]

#: Frames per second of the play loop (one environment step per frame).
PLAY_FPS = 20

# key name -> (forward, left, turn) intent; pygame key codes are looked up at run time
_KEY_INTENT = {
    "up": (1, 0, 0), "w": (1, 0, 0),
    "down": (-1, 0, 0), "s": (-1, 0, 0),
    "left": (0, 1, 0), "a": (0, 1, 0),
    "right": (0, -1, 0), "d": (0, -1, 0),
    "q": (0, 0, 1), "e": (0, 0, -1),
}


def key_action(held, dynamics: str, discrete_table=None):
    """The action for the set ``held`` of pygame key names (``"up"``, ``"w"``, ...).

    Holonomic: ``(forward, left, turn)``; unicycle: ``(forward, turn)``, where the
    left/right keys turn.  With ``discrete_table`` (the ``(name, action)`` rows of
    :data:`~polyworld.sim.motion.DISCRETE_ACTIONS`) the index of the nearest row.

    >>> key_action({"up", "q"}, "holonomic").tolist()
    [1.0, 0.0, 1.0]
    >>> key_action({"up", "left"}, "unicycle").tolist()
    [1.0, 1.0]
    """
    f = l = t = 0.0
    for name in held:
        df, dl, dt = _KEY_INTENT.get(name, (0, 0, 0))
        f, l, t = f + df, l + dl, t + dt
    f, l, t = (float(np.clip(v, -1.0, 1.0)) for v in (f, l, t))
    if dynamics == "unicycle":
        a = np.array([f, float(np.clip(t + l, -1.0, 1.0))])
    else:
        a = np.array([f, l, t])
    if discrete_table is None:
        return a.astype(np.float32)
    table = np.array([row[1] for row in discrete_table])
    return int(np.argmin(np.sum((table - a) ** 2, axis=1)))


class Player:
    """The play loop around one environment made with ``render_mode="human"``.

    :meth:`frame` handles the window's pending events (keys, quit) and takes one step;
    :meth:`run` repeats it until the player quits.  Key presses arrive through the
    renderer's event queue, so scripted events (``pygame.event.post``) drive it too.
    """

    def __init__(self, env, seed=None, out=sys.stdout):
        u = env.unwrapped
        if getattr(u, "render_mode", None) != "human":
            raise ValueError(
                f"env render_mode (current value: {getattr(u, 'render_mode', None)!r}) must be 'human': "
                "make it with gym.make(id, render_mode='human')"
            )
        self.env = env
        self.out = out
        self.held: set[str] = set()
        self.quit = False
        self.episodes = 0
        self.steps = 0
        self.episode_return = 0.0
        self._table = None
        if u.action_type == "discrete":
            from polyworld.sim.motion import DISCRETE_ACTIONS

            self._table = DISCRETE_ACTIONS[u.dynamics]
        self._dynamics = u.dynamics
        self.env.reset(seed=seed)

    @property
    def _renderer(self):
        return self.env.unwrapped._renderer

    def handle(self, events) -> None:
        """Update the held keys and the quit/reset requests from pygame events."""
        import pygame as pg

        for ev in events:
            if ev.type == pg.QUIT:
                self.quit = True
            elif ev.type == pg.KEYDOWN:
                name = pg.key.name(ev.key)
                if name == "escape":
                    self.quit = True
                elif name == "r":
                    self._new_episode("reset by the player")
                else:
                    self.held.add(name)
            elif ev.type == pg.KEYUP:
                self.held.discard(pg.key.name(ev.key))

    def _new_episode(self, why: str) -> None:
        self.episodes += 1
        print(f"episode {self.episodes}: {why}, return {self.episode_return:.2f}, {self.steps} steps", file=self.out)
        self.steps = 0
        self.episode_return = 0.0
        self.env.reset()

    def frame(self) -> None:
        """Handle the pending events, then take one step with the held keys' action."""
        r = self._renderer
        if r is not None:
            self.handle(r.take_events())
            if r.window_closed:
                self.quit = True
        if self.quit:
            return
        a = key_action(self.held, self._dynamics, self._table)
        _, reward, terminated, truncated, info = self.env.step(a)
        self.steps += 1
        self.episode_return += float(reward)
        if terminated or truncated:
            if info.get("is_success"):
                why = "goal reached"
            elif terminated:
                why = "collision"
            else:
                why = "time limit"
            self._new_episode(why)

    def run(self, max_frames=None) -> int:
        """Play until the player quits (or ``max_frames`` frames); returns the frames played."""
        n = 0
        while not self.quit and (max_frames is None or n < max_frames):
            self.frame()
            n += 1
        return n


def main(argv=None) -> int:
    import gymnasium as gym

    import polyworld  # noqa: F401  (registers the IDs)

    ids = sorted(k for k in gym.registry if k.startswith("polyworld/"))
    ap = argparse.ArgumentParser(prog="python -m polyworld.view.play", description=__doc__.split("\n")[0])
    ap.add_argument("env_id", nargs="?", default="polyworld/Navigate-v0", help=f"one of {ids}")
    ap.add_argument("--seed", type=int, default=None, help="seed of the first reset")
    ap.add_argument("--world", default=None, help="a layout name or a .json/.toml world file")
    ap.add_argument("--robot", default=None, help="a robot preset (box, triangle, lshape, rod)")
    ap.add_argument("--fps", type=float, default=PLAY_FPS, help="frames (steps) per second")
    ap.add_argument("--max-frames", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.env_id not in ids:
        ap.error(f"env_id (current value: {a.env_id!r}) must be one of {ids}")
    kwargs = {k: v for k, v in (("world", a.world), ("robot", a.robot)) if v is not None}
    env = gym.make(a.env_id, render_mode="human", **kwargs)
    env.unwrapped.metadata = dict(env.unwrapped.metadata, render_fps=a.fps)
    print(__doc__.split("Examples")[0].split("\n", 2)[2].strip())
    player = Player(env, seed=a.seed)
    try:
        player.run(a.max_frames)
    finally:
        env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
