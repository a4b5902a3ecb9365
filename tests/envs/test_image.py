"""Image observations of NavigateEnv (observation_mode="image" / "image+vector"; polyworld/geometry/raster.py).

The rasterizer is checked against the pixel-by-pixel reference of tests/naive.py
(``naive.egocentric_image``) on random worlds and poses with fixed seeds, and on
degenerate cases built so that pixel centres fall exactly on edges and vertices
(heading 0, dyadic coordinates: every operation is exact, so "closed sets" must show
without any excuse band).  The vector environment's images equal N single
environments' bit for bit, autoresets included.
"""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import naive
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import polyworld as pw
from polyworld.constants import REL_EPS, length_scale
from polyworld.envs.navigate import IMAGE_SIZE_RANGE, NavigateEnv

#: Half-width of the band around a boundary inside which the reference excuses a
#: disagreement (both answers are right there): a thousand times the rasterizer's own
#: containment tolerance REL_EPS * s, far above the round-off that separates the
#: reference's world-frame arithmetic from the kernel's robot-frame arithmetic.
BAND_REL = 1000 * REL_EPS


def _world_scale(world):
    b = np.asarray(world.bounds, dtype=float).reshape(2, 2)
    return length_scale(world.packed.vertices, b)


def check_against_naive(env, pose, goal):
    img = env.observe_image(pose, goal)
    band = BAND_REL * _world_scale(env.world)
    ref, doubt = naive.egocentric_image(
        env.world, pose, goal, env.image_size, env.image_extent, env.success_radius, band
    )
    bad = (img != ref) & ~doubt
    assert not bad.any(), (pose, goal, np.argwhere(bad)[:5].tolist())
    assert doubt.mean() < 0.01, (pose, goal)  # the band excuses only a handful of pixels
    return img, ref


# ----------------------------------------------------------------------------- the reference
@pytest.mark.parametrize(
    "world, robot, n, extent",
    [
        ("cluttered", None, 32, None),
        ("maze", None, 24, 6.0),
        (pw.World.generate(n_obstacles=14, seed=5, robot="lshape"), None, 33, 3.3),  # non-convex robot and obstacles
        ("piano", None, 20, 5.0),
        ("cluttered", "triangle", 17, 1.7),
    ],
)
def test_matches_the_pixel_by_pixel_reference_on_random_poses(world, robot, n, extent):
    env = NavigateEnv(world=world, robot=robot, observation_mode="image", image_size=n, image_extent=extent)
    rng = np.random.default_rng(7)
    b = env.world.bounds
    set_pixels = 0
    for _ in range(8):
        # poses anywhere, also right at (and past) the bounds: the window reaches beyond the walls
        pose = (rng.uniform(b[0] - 0.5, b[2] + 0.5), rng.uniform(b[1] - 0.5, b[3] + 0.5), rng.uniform(-math.pi, math.pi))
        goal = (rng.uniform(b[0], b[2]), rng.uniform(b[1], b[3]))
        img, _ = check_against_naive(env, pose, goal)
        set_pixels += int((img[..., 0] > 0).sum())
    assert set_pixels > 0


def test_obstacle_channel_is_polygon_contains_at_the_pixel_centres():
    """A second reference: Polygon.contains (closed, REL_EPS) at polyworld.geometry.raster.pixel_centres, 64 x 64."""
    from polyworld.geometry.raster import pixel_centres
    from polyworld.sim.world import WALL_THICKNESS

    env = NavigateEnv(world="cluttered", observation_mode="image")
    xmin, ymin, xmax, ymax = env.world.bounds
    rng = np.random.default_rng(11)
    for _ in range(5):
        pose = (rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-math.pi, math.pi))
        P = pixel_centres(pose, 64, env.image_extent).reshape(-1, 2)
        inside = np.zeros(len(P), dtype=bool)
        for O in env.world.all_obstacles:
            inside |= O.contains(P)
        T = WALL_THICKNESS
        inside |= (P[:, 0] < xmin - T) | (P[:, 0] > xmax + T) | (P[:, 1] < ymin - T) | (P[:, 1] > ymax + T)
        img = env.observe_image(pose, (5.0, 5.0))
        assert np.array_equal(img[..., 0].reshape(-1) == 255, inside), pose


def test_the_default_image_of_navigate_v0_matches_the_reference():
    env = gym.make("polyworld/Navigate-v0", observation_mode="image").unwrapped
    assert (env.image_size, env.image_extent) == (64, 2.0 * env.sensor_range)
    obs, _ = env.reset(seed=3)
    check_against_naive(env, env.pose, env.goal)
    assert np.array_equal(obs, env.observe_image())


def test_degenerate_pixel_centres_exactly_on_edges_and_vertices():
    """Heading 0, pose (5, 5), 16 pixels over 4 units: centres at 5 +- 0.125, 5 +- 0.375, ...

    Boxes whose edges run exactly through rows and columns of centres, two boxes sharing
    an edge, a triangle with a vertex exactly on a centre: the centres on the boundary
    are set (closed sets), the next ones out are not, with no excuse band.
    """
    a = pw.Polygon([(5.125, 5.125), (5.625, 5.125), (5.625, 5.375), (5.125, 5.375)])  # edges through centres
    b = pw.Polygon([(5.625, 5.125), (6.125, 5.125), (6.125, 5.375), (5.625, 5.375)])  # shares a's right edge
    tri = pw.Polygon([(3.875, 3.875), (4.625, 3.875), (3.875, 4.625)])  # hypotenuse through centres
    world = pw.World([a, b, tri], bounds=(0, 0, 10, 10))
    env = NavigateEnv(world=world, observation_mode="image", image_size=16, image_extent=4.0, success_radius=0.25)
    img = env.observe_image((5.0, 5.0, 0.0), (5.0 - 0.375, 5.0 + 0.625))

    def pixel(px, py):  # the pixel whose centre is world point (px, py) at heading 0
        u, v = px - 5.0, py - 5.0
        r, k = (2.0 - u) / 0.25 - 0.5, (2.0 - v) / 0.25 - 0.5
        assert r == int(r) and k == int(k)
        return int(r), int(k)

    on = lambda px, py: img[pixel(px, py) + (0,)] == 255  # noqa: E731
    # a and b: x in [5.125, 6.125], y in [5.125, 5.375], every boundary centre included
    for px in (5.125, 5.375, 5.625, 5.875):
        for py in (5.125, 5.375):
            assert on(px, py), (px, py)
    assert not on(4.875, 5.125) and not on(5.125, 4.875) and not on(5.125, 5.625)
    # the triangle: vertices and hypotenuse x + y = 8.5 pass through centres
    for px, py in ((3.875, 3.875), (4.625, 3.875), (3.875, 4.625), (4.125, 4.375), (4.375, 4.125)):
        assert on(px, py), (px, py)
    assert not on(4.375, 4.375) and not on(4.625, 4.125)
    # goal disk of radius 0.25 about a pixel centre: the four centres 0.25 away are on it
    gr, gk = pixel(4.625, 5.625)
    disk = np.argwhere(img[..., 1] == 255)
    assert sorted(map(tuple, disk.tolist())) == sorted([(gr, gk), (gr - 1, gk), (gr + 1, gk), (gr, gk - 1), (gr, gk + 1)])
    # and the reference agrees everywhere, with no excuse needed off the boundaries
    ref, _ = naive.egocentric_image(world, (5.0, 5.0, 0.0), (4.625, 5.625), 16, 4.0, 0.25, 0.0)
    assert np.array_equal(img, ref)


def test_window_partly_outside_the_world_fills_the_outside():
    env = NavigateEnv(world="empty", observation_mode="image", image_size=16, image_extent=4.0)
    b = env.world.bounds
    # heading 0: row r is at x = b0 + 0.125 + u_r, u_r = 2 - (r + 1/2) 0.25
    img = env.observe_image((b[0] + 0.125, 5.0, 0.0), (5.0, 5.0))
    # rows with u <= -0.125 (x <= b0) are obstacles: the 8 rows below the middle but one, and beyond
    rows = np.flatnonzero(img[..., 0].all(axis=1))
    assert rows.tolist() == list(range(8, 16))  # u_8 = -0.125: on the bound, closed
    assert not img[:8, :, 0].any()
    # far outside, beyond the 1-unit walls, is still obstacle
    img = env.observe_image((b[0] - 3.0, b[1] - 3.0, 0.3), (5.0, 5.0))
    assert img[..., 0].all()
    check_against_naive(env, (b[0] - 0.4, b[3] + 0.2, 2.0), (5.0, 5.0))


def test_large_coordinates():
    """A world near (1e6, 1e6): the shift to the robot frame happens on the half-plane offsets."""
    o = 1.0e6
    obstacles = [P.transformed((o, o, 0.0)) for P in pw.World.generate(n_obstacles=10, seed=2).obstacles]
    world = pw.World(obstacles, bounds=(o, o, o + 10, o + 10))
    env = NavigateEnv(world=world, observation_mode="image", image_size=24, image_extent=4.0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        pose = (o + rng.uniform(0, 10), o + rng.uniform(0, 10), rng.uniform(-math.pi, math.pi))
        check_against_naive(env, pose, (o + rng.uniform(0, 10), o + rng.uniform(0, 10)))


def test_goal_outside_the_window_gives_a_marker_on_the_border():
    env = NavigateEnv(world="empty", observation_mode="image", image_size=32, image_extent=4.0)
    # goal straight ahead far away: the marker straddles the top border, centred
    img = env.observe_image((2.0, 5.0, 0.0), (9.0, 5.0))
    g = img[..., 1]
    assert set(np.unique(g).tolist()) == {0, 128}
    rows, cols = np.nonzero(g)
    assert rows.min() == 0 and cols.min() + cols.max() == 31  # symmetric about the heading
    # goal to the left (+y at heading 0): the marker on the left border
    g = env.observe_image((5.0, 2.0, 0.0), (5.0, 9.0))[..., 1]
    rows, cols = np.nonzero(g)
    assert cols.min() == 0 and rows.min() + rows.max() == 31
    # inside the window: the disk itself, value 255 only
    g = env.observe_image((5.0, 5.0, 0.0), (5.5, 5.5))[..., 1]
    assert set(np.unique(g).tolist()) == {0, 255}


def test_robot_channel_is_the_footprint_heading_up():
    env = NavigateEnv(world="empty", robot="box", observation_mode="image", image_size=64, image_extent=4.0)
    img = env.observe_image((5.0, 5.0, 1.0), (5.0, 5.0))
    rows, cols = np.nonzero(img[..., 2])
    # the box is 0.5 long (forward: up the image) and 0.3 wide: 8 x 4 pixel centres
    assert (rows.max() - rows.min() + 1, cols.max() - cols.min() + 1) == (8, 4)
    assert rows.min() + rows.max() == 63 and cols.min() + cols.max() == 63  # centred
    # the same at any heading and position: egocentric
    assert np.array_equal(img[..., 2], env.observe_image((3.0, 7.0, -2.5), (5.0, 5.0))[..., 2])


def test_heading_points_up_and_left_is_left():
    world = pw.World([pw.Polygon.box(0.5, 0.5).transformed((5.0, 6.5, 0.0))], bounds=(0, 0, 10, 10))
    env = NavigateEnv(world=world, observation_mode="image", image_size=32, image_extent=4.0)
    # facing +y: the box 1.5 ahead is in the upper half, centred
    rows, cols = np.nonzero(env.observe_image((5.0, 5.0, math.pi / 2), (5.0, 5.0))[..., 0])
    assert rows.max() < 16 and abs(cols.mean() - 15.5) < 0.5
    # facing +x: the box is to the left
    rows, cols = np.nonzero(env.observe_image((5.0, 5.0, 0.0), (5.0, 5.0))[..., 0])
    assert cols.max() < 16 and abs(rows.mean() - 15.5) < 0.5


# ----------------------------------------------------------------------------- the environment
def test_spaces_and_observations():
    env = gym.make("polyworld/Navigate-v0", observation_mode="image", image_size=48)
    sp = env.observation_space
    assert isinstance(sp, gym.spaces.Box) and sp.shape == (48, 48, 3) and sp.dtype == np.uint8
    assert (sp.low.min(), sp.high.max()) == (0, 255)
    obs, _ = env.reset(seed=1)
    assert obs in sp
    obs, *_ = env.step(env.action_space.sample())
    assert obs in sp and np.array_equal(obs, env.unwrapped.observe_image())
    both = gym.make("polyworld/Navigate-v0", observation_mode="image+vector", image_size=48)
    assert set(both.observation_space.spaces) == {"image", "vector"}
    o, _ = both.reset(seed=1)
    assert o in both.observation_space
    assert o["vector"].shape == gym.make("polyworld/Navigate-v0").observation_space.shape


def test_the_vector_mode_trajectory_is_unchanged():
    """The combined mode's vector part equals the default mode's, bit for bit, step after step."""
    a = gym.make("polyworld/NavigateLidar-v0")
    b = gym.make("polyworld/NavigateLidar-v0", observation_mode="image+vector")
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    a.action_space.seed(0)
    for t in range(300):
        assert np.array_equal(oa, ob["vector"]), t
        act = a.action_space.sample()
        oa, ra, ta, ua, ia = a.step(act)
        ob, rb, tb, ub, ib = b.step(act)
        assert (ra, ta, ua, ia) == (rb, tb, ub, ib)
        if ta or ua:
            oa, _ = a.reset()
            ob, _ = b.reset()


@pytest.mark.parametrize("mode", ["image", "image+vector"])
def test_checkers_and_pickle(mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("polyworld/Navigate-v0", observation_mode=mode).unwrapped
    check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=True)
    clone = pickle.loads(pickle.dumps(env))
    o1, _ = env.reset(seed=2)
    o2, _ = clone.reset(seed=2)
    o1, o2 = (o if isinstance(o, dict) else {"image": o} for o in (o1, o2))
    assert all(np.array_equal(o1[k], o2[k]) for k in o1)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"observation_mode": "pixels"},
         r"observation_mode \(current value: 'pixels'\) must be one of \['vector', 'image', 'image\+vector'\]"),
        ({"observation_mode": "image", "image_size": 4}, r"image_size \(current value: 4\) must be an integer in \[8, 512\]"),
        ({"image_size": 100000}, r"image_size \(current value: 100000\)"),
        ({"image_size": 16.0}, r"image_size \(current value: 16.0\)"),
        ({"image_size": True}, r"image_size \(current value: True\)"),
        ({"image_extent": 0.0}, r"image_extent \(current value: 0.0\)"),
        ({"image_extent": -2.0}, r"image_extent \(current value: -2.0\)"),
        ({"image_extent": math.inf}, r"image_extent \(current value: inf\)"),
        ({"image_extent": math.nan}, r"image_extent \(current value: nan\)"),
        ({"observation_mode": "image", "goal_conditioned": True}, r"observation_mode \(current value: 'image'\) must be 'vector'"),
    ],
)
def test_bad_arguments_raise_naming_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NavigateEnv(**kwargs)
    assert IMAGE_SIZE_RANGE == (8, 512)


def test_observe_image_checks_its_arguments():
    env = NavigateEnv()
    with pytest.raises(ValueError, match=r"pose \(current value: \(1, 2\)\)"):
        env.observe_image(pose=(1, 2))
    with pytest.raises(ValueError, match=r"goal \(current value: \(nan, 2\)\)"):
        env.observe_image(pose=(1, 2, 0), goal=(math.nan, 2))


# ----------------------------------------------------------------------------- the vector environment
@pytest.mark.parametrize(
    "mode, autoreset, parallel",
    [
        ("image", AutoresetMode.NEXT_STEP, False),
        ("image+vector", AutoresetMode.SAME_STEP, False),
        ("image", AutoresetMode.SAME_STEP, True),  # the threaded build of the kernel
    ],
)
def test_vector_env_equals_single_envs_bit_for_bit(mode, autoreset, parallel):
    """3 environments, 400 steps, episodes of at most 60 steps and a wide success radius: many autoresets."""
    n, seed, kw = 3, 11, dict(observation_mode=mode, image_size=32, success_radius=1.5)
    venv = gym.make_vec("polyworld/Navigate-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        max_episode_steps=60, autoreset_mode=autoreset, parallel=parallel, **kw)  # fmt: skip
    singles = [gym.make("polyworld/Navigate-v0", max_episode_steps=60, **kw) for _ in range(n)]
    as_dict = lambda o: o if isinstance(o, dict) else {"image": o}  # noqa: E731
    vo, _ = venv.reset(seed=seed)
    so = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    venv.action_space.seed(seed)
    done = [False] * n
    ends = 0
    for t in range(400):
        for i in range(n):
            assert all(np.array_equal(as_dict(vo)[k][i], as_dict(so[i])[k]) for k in as_dict(so[i])), (t, i)
        actions = venv.action_space.sample()
        vo, vr, vte, vtr, vinfo = venv.step(actions)
        for i, e in enumerate(singles):
            if autoreset is AutoresetMode.NEXT_STEP and done[i]:
                so[i], _ = e.reset()
                done[i] = False
                continue
            o, r, te, tr, _ = e.step(actions[i])
            assert r == vr[i] and te == vte[i] and tr == vtr[i], (t, i)
            if te or tr:
                ends += 1
                if autoreset is AutoresetMode.SAME_STEP:
                    fo = as_dict(vinfo["final_obs"])
                    assert all(np.array_equal(fo[k][i], as_dict(o)[k]) for k in fo), (t, i)
                    o, _ = e.reset()
                else:
                    done[i] = True
            so[i] = o
    assert ends >= 10
    venv.close()


# ----------------------------------------------------------------------------- stable-baselines3
def test_sb3_vec_env_serves_images_and_terminal_observations():
    from stable_baselines3.common.vec_env import VecTransposeImage

    from polyworld.envs.vector import SB3VecEnv

    venv = VecTransposeImage(SB3VecEnv(gym.make_vec("polyworld/Navigate-v0", num_envs=2, max_episode_steps=5,
                                                    observation_mode="image", image_size=32)))  # fmt: skip
    assert venv.observation_space.shape == (3, 32, 32)
    obs = venv.reset()
    assert obs.shape == (2, 3, 32, 32) and obs.dtype == np.uint8
    for _ in range(5):
        obs, rew, dones, infos = venv.step(np.zeros((2, 3), dtype=np.float32))
    assert dones.all()
    assert all(i["terminal_observation"].shape == (3, 32, 32) for i in infos)
    venv.close()


@pytest.mark.slow
def test_sb3_cnn_and_multi_input_policies_train():
    """PPO with CnnPolicy on the image and MultiInputPolicy on the combined mode: a tiny budget runs."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from polyworld.envs.vector import SB3VecEnv

    for mode, policy in (("image", "CnnPolicy"), ("image+vector", "MultiInputPolicy")):
        if mode == "image":  # DummyVecEnv of single environments
            venv = make_vec_env("polyworld/Navigate-v0", n_envs=2, seed=0, env_kwargs={"observation_mode": mode})
        else:  # the native vector environment
            venv = SB3VecEnv(gym.make_vec("polyworld/Navigate-v0", num_envs=2, observation_mode=mode))
        model = PPO(policy, venv, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu")
        model.learn(total_timesteps=512)
        obs = venv.reset()
        action, _ = model.predict(obs, deterministic=True)
        assert action.shape == (2, 3)
        venv.close()


def _scanline_reference(env, pose, goal):
    """The kernel's own per-pixel predicates, evaluated at every pixel centre in plain Python floats.

    The scanline must give exactly this (no band): half-plane rows moved into the robot
    frame as the kernel does, ``A u + B v - C <= tol`` for every row of a part; the disk
    test ``du^2 + dv^2 <= rho^2``.  (IEEE double arithmetic in the same order as the
    kernel: equal bit for bit.)
    """
    from polyworld.envs._kernels import P_IMG_HALF, P_IMG_PIX, P_IMG_TOL

    sc = env._imaging
    n = env.image_size
    h, p, tol = (float(sc.params[i]) for i in (P_IMG_HALF, P_IMG_PIX, P_IMG_TOL))
    x, y, th = (float(v) for v in pose)
    c, s = math.cos(th), math.sin(th)
    cen = [h - (i + 0.5) * p for i in range(n)]
    img = np.zeros((n, n, 3), dtype=np.uint8)

    def fill(ch, val, H, rows, x, y, c, s):
        A = [a * c + b * s for a, b, _ in H[rows]]
        B = [b * c - a * s for a, b, _ in H[rows]]
        C = [cc - (a * x + b * y) for a, b, cc in H[rows]]
        for r in range(n):
            for k in range(n):
                if all(Aj * cen[r] + Bj * cen[k] - Cj <= tol for Aj, Bj, Cj in zip(A, B, C)):
                    img[r, k, ch] = val

    woff = sc.woff
    for q in range(sc.parts):
        fill(0, 255, sc.H.tolist(), slice(woff[q], woff[q + 1]), x, y, c, s)
    Hl = sc.H.tolist()
    for j in range(woff[-1], woff[-1] + 4):
        fill(0, 255, Hl, slice(j, j + 1), x, y, c, s)
    ex, ey = goal[0] - x, goal[1] - y
    gu, gv = c * ex + s * ey, -s * ex + c * ey
    rr = env.success_radius * env.success_radius
    m = max(abs(gu), abs(gv))
    disks = ([(gu * (h / m), gv * (h / m), 128)] if m > h else []) + [(gu, gv, 255)]
    for du0, dv0, val in disks:
        for r in range(n):
            for k in range(n):
                du, dv = cen[r] - du0, cen[k] - dv0
                if du * du + dv * dv <= rr:
                    img[r, k, 1] = val
    for q in range(sc.roff.shape[0] - 1):
        fill(2, 255, sc.RH.tolist(), slice(sc.roff[q], sc.roff[q + 1]), 0.0, 0.0, 1.0, 0.0)
    return img


@pytest.mark.parametrize("world", ["cluttered", "maze"])
def test_scanline_equals_the_per_pixel_predicate_bit_for_bit(world):
    env = NavigateEnv(world=world, robot="lshape", observation_mode="image", image_size=24, image_extent=5.0)
    rng = np.random.default_rng(3)
    for _ in range(6):
        pose = (rng.uniform(-0.5, 10.5), rng.uniform(-0.5, 10.5), rng.uniform(-math.pi, math.pi))
        goal = (rng.uniform(0, 10), rng.uniform(0, 10))
        assert np.array_equal(env.observe_image(pose, goal), _scanline_reference(env, pose, goal)), pose
