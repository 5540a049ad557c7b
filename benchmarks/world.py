"""World figures: physics and world step cost, render cost, MPC solve times, goals reached, collisions."""

from __future__ import annotations

from functools import partial

import numpy as np

from benchmarks._timing import median_ms
from estimation.grid import Grid
from planning.motion.navigation import Navigator
from planning.motion.robber import RandomGoalRobber
from world import names
from world.scenes import load_scene
from world.simulation import World

RESOLUTIONS = ((160, 120), (320, 240), (640, 480))


def room_goals(grid: Grid, rng: np.random.Generator, per_room: int) -> list[tuple[str, tuple[float, float]]]:
    """`per_room` uniformly random feasible cell centres in every room of the grid's layout."""
    assert grid.layout is not None
    goals = []
    for _ in range(per_room):
        for room in grid.layout.rooms:
            cells = np.argwhere(grid.room_mask(room.name))
            row, col = cells[rng.integers(len(cells))]
            goals.append((room.name, grid.centre_of(int(row), int(col))))
    return goals


def step_and_render_ms(world: World, repeats: int) -> dict:
    """Median costs of a physics step (the substeps of one decision step), a world step and a frame at
    each resolution of RESOLUTIONS, in ms."""
    physics = world.physics

    def physics_step() -> None:
        for _ in range(world.substeps * world.controls_per_step):
            physics.step()

    physics_step_ms = median_ms(physics_step, repeats)
    world.reset()
    world_step_ms = median_ms(lambda: world.step(lambda pose: (0.2, 0.3)), repeats)

    world.reset(cop_pose=(0.0, 0.0, 0.0), robber_pose=(1.0, 0.0, 0.0))  # the robber in the cop's view
    render_ms = {}
    for width, height in RESOLUTIONS:
        world.render(names.COP_CAMERA, width, height)  # first frame builds the renderer
        render_ms[f"{width}x{height}"] = median_ms(
            partial(world.render, names.COP_CAMERA, width, height), repeats
        )
    return {
        "physics_step_ms": round(physics_step_ms, 3),
        "world_step_ms": round(world_step_ms, 3),
        "render_ms": {k: round(v, 3) for k, v in render_ms.items()},
    }


def drive(world: World, grid: Grid, goals: list[tuple[str, tuple[float, float]]]) -> dict:
    """The cop driven from goal to goal (at most 180 steps each), the robber roaming: the MPC's solve
    times and solvers, the goals reached, the collisions and the replans."""
    world.reset()
    navigator = Navigator(grid)
    solves: list[float] = []
    solvers: dict[str, int] = {}
    collisions = contact_steps = reached = 0

    def controller(pose: tuple[float, float, float]) -> tuple[float, float]:
        before = navigator.last_solution
        command = navigator.command(pose)
        sol = navigator.last_solution
        if sol is not None and sol is not before:
            solves.append(sol.solve_ms)
            solvers[sol.solver] = solvers.get(sol.solver, 0) + 1
        return command

    drive_s = 0.0
    for _, goal in goals:
        navigator.set_goal(goal, world.cop_pose())
        for _ in range(180):
            report = world.step(controller)
            collisions += report.cop_collisions
            contact_steps += report.cop_contacts
            drive_s += 1.0
            if navigator.reached:
                reached += 1
                break
    return {
        "mpc_solve_ms_median": round(float(np.median(solves)), 3),
        "mpc_solve_ms_p95": round(float(np.percentile(solves, 95)), 3),
        "mpc_solves": len(solves),
        "mpc_solvers": solvers,
        "goals_total": len(goals),
        "goals_reached": reached,
        "collisions": collisions,
        "cop_contact_substeps": contact_steps,
        "replans": navigator.replans,
        "drive_s": drive_s,
    }


def run(quick: bool = False) -> dict:
    scene = load_scene("fleming")
    grid = Grid.for_layout(scene.layout)
    seeds = np.random.SeedSequence(2016).spawn(3)
    robber = RandomGoalRobber(grid, np.random.default_rng(seeds[0]))
    world = World(scene, robber, seed=seeds[1])
    costs = step_and_render_ms(world, repeats=20 if quick else 100)
    world.close()
    # The cop drives from goal to goal, two (one in quick mode) in each room, the robber roaming.
    goals = room_goals(grid, np.random.default_rng(seeds[2]), per_room=1 if quick else 2)
    return {**costs, **drive(world, grid, goals)}
