"""python -m polyworld.view.play, driven headless by scripted key events (SDL dummy driver)."""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import polyworld  # noqa: E402,F401
from polyworld.view.play import Player, key_action  # noqa: E402

pg = pytest.importorskip("pygame")


def _post(kind, key):
    pg.event.post(pg.event.Event(kind, key=key, mod=0, unicode="", scancode=0))


def _player(env_id, **kw):
    env = gym.make(env_id, render_mode="human", **kw)
    env.unwrapped.metadata = dict(env.unwrapped.metadata, render_fps=1000)
    out = io.StringIO()
    return env, Player(env, seed=0, out=out), out


def test_key_actions_for_each_dynamics_and_the_discrete_tables():
    from polyworld.envs.navigate import DISCRETE_ACTIONS

    assert key_action(set(), "holonomic").tolist() == [0.0, 0.0, 0.0]
    assert key_action({"up", "w"}, "holonomic").tolist() == [1.0, 0.0, 0.0]  # clipped to [-1, 1]
    assert key_action({"down", "right", "e"}, "holonomic").tolist() == [-1.0, -1.0, -1.0]
    assert key_action({"left"}, "unicycle").tolist() == [0.0, 1.0]
    assert key_action({"up", "d"}, "unicycle").tolist() == [1.0, -1.0]
    table = DISCRETE_ACTIONS["holonomic"]
    names = [row[0] for row in table]
    assert names[key_action(set(), "holonomic", table)] == "stop"
    assert names[key_action({"up", "q"}, "holonomic", table)] == "forward + rotate left"
    assert names[key_action({"a"}, "holonomic", table)] == "strafe left"
    u = DISCRETE_ACTIONS["unicycle"]
    assert [r[0] for r in u][key_action({"right"}, "unicycle", u)] == "rotate right"


def test_held_forward_key_drives_the_robot_along_its_heading():
    env, player, _ = _player("polyworld/Navigate-v0", world="empty")
    u = env.unwrapped
    env.reset(options={"start": (3.0, 5.0, 0.3), "goal": (8.5, 8.5)})
    q0 = u.pose.copy()
    _post(pg.KEYDOWN, pg.K_UP)
    player.run(max_frames=5)
    q1 = u.pose.copy()
    d = q1[:2] - q0[:2]
    assert np.linalg.norm(d) > 0.1 and abs(math.atan2(d[1], d[0]) - 0.3) < 1e-6
    _post(pg.KEYUP, pg.K_UP)
    player.run(max_frames=3)
    assert np.allclose(u.pose, q1)  # released: standing still
    env.close()


def test_reset_and_quit_keys():
    env, player, out = _player("polyworld/NavigateUnicycle-v0")
    _post(pg.KEYDOWN, pg.K_LEFT)
    player.run(max_frames=2)
    th = env.unwrapped.pose[2]
    _post(pg.KEYDOWN, pg.K_r)
    player.run(max_frames=1)
    assert player.episodes == 1 and "episode 1: reset by the player" in out.getvalue()
    assert env.unwrapped.pose[2] != th
    _post(pg.KEYDOWN, pg.K_ESCAPE)
    assert player.run(max_frames=100) == 1 and player.quit
    env.close()


def test_discrete_id_plays_and_requires_human_mode():
    env, player, _ = _player("polyworld/NavigateDiscrete-v0")
    _post(pg.KEYDOWN, pg.K_q)
    th0 = env.unwrapped.pose[2]
    player.run(max_frames=3)
    assert env.unwrapped.pose[2] != th0  # "rotate left"
    env.close()
    with pytest.raises(ValueError, match=r"render_mode \(current value: 'rgb_array'\) must be 'human'"):
        Player(gym.make("polyworld/Navigate-v0", render_mode="rgb_array"))


def test_command_line_runs_headless_and_rejects_unknown_ids():
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    ok = subprocess.run([sys.executable, "-m", "polyworld.view.play", "polyworld/NavigateLidar-v0", "--seed", "1",
                         "--max-frames", "3", "--fps", "1000"], env=env, capture_output=True, text=True, timeout=600)
    assert ok.returncode == 0, ok.stderr
    assert "Esc" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "polyworld.view.play", "polyworld/Nope-v0"], env=env,
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "env_id (current value: 'polyworld/Nope-v0') must be one of" in bad.stderr
