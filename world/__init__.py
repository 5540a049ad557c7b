"""The bottom layer: scene files, the pure-data map (Layout), MuJoCo physics, the world and its renders.

Importing this package, or any module in it, has no side effects: MuJoCo is imported on first use
(world.backend), which is also where headless rendering is chosen.
"""
