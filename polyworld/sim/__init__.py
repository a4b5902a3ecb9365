"""The world model, built on :mod:`polyworld.geometry`.

``world`` (obstacles, bounds, the robot, named layouts and files), ``moving`` (moving
obstacles), ``motion`` (a robot's motion between poses, advanced conservatively so that
it never passes through a wall), ``sweep`` (the same against moving obstacles),
``multisweep`` (K robots at once), ``planning`` (the C-space lattice planner) and
``tasks`` (certified start-goal tasks and geodesic fields).  Nothing here draws, and
nothing here imports :mod:`polyworld.view` or :mod:`polyworld.envs`.
"""
