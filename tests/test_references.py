"""The references that read the truth: the clairvoyant's choice against a plain loop, every question asked
by all-questions, the intercepting cop's aim against a plain loop, and the robber's forecast against its
real course."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.queries import Query, QuerySet
from planning.motion.intercept import InterceptCop, InterceptSettings
from planning.motion.navigation import Navigator
from planning.motion.paths import PathPlanner
from planning.motion.robber import RandomGoalRobber
from planning.questions.references import Clairvoyant
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings


def test_the_clairvoyant_asks_what_puts_the_most_belief_near_the_robber() -> None:
    rows, cols = 3, 4
    centres = np.stack(np.meshgrid(np.arange(cols) + 0.5, np.arange(rows) + 0.5), axis=-1)  # 1 m cells
    belief = np.full((rows, cols), 1.0 / 12)
    left = np.zeros((rows, cols))
    left[:, :2] = 0.9
    corner = np.zeros((rows, cols))
    corner[2, 3] = 0.95
    queries = QuerySet.of([Query("left?", left + 0.05), Query("corner?", corner + 0.02)])
    robber = (3.5, 2.5, 0.0)  # in the corner cell
    chooser = Clairvoyant(queries, lambda: robber, centres, radius=1.5)
    masses = chooser.masses(belief)
    plain = []
    for p in queries.p_yes:
        truthful = p[2, 3] > 0.5
        posterior = belief * (p if truthful else 1.0 - p)
        posterior /= posterior.sum()
        near = [
            posterior[r, c]
            for r in range(rows)
            for c in range(cols)
            if math.hypot(centres[r, c, 0] - 3.5, centres[r, c, 1] - 2.5) <= 1.5
        ]
        plain.append(sum(near))
    assert masses == pytest.approx(plain, rel=1e-12)
    decision = chooser.select(belief)
    assert decision is not None and decision.index == 1  # "corner?" answered yes leaves most there


@pytest.mark.slow
def test_all_questions_asks_every_question_each_period_and_the_oracle_none() -> None:
    with Episode("fleming", EpisodeSettings(steps=6, scheduler="all-questions", questions="paper")) as env:
        result = env.run(3)
    steps = [q.step for q in result.questions]
    assert len(result.questions) == 2 * 16 and steps.count(0) == 16 and steps.count(5) == 16
    assert {q.question for q in result.questions} == set(env.queries.texts)


def straight_cop(grid_planner: tuple) -> InterceptCop:
    grid, planner = grid_planner
    robber = (-6.0, 0.2, 0.0)  # heading east along the hallway

    def course(horizon_s: float, dt_s: float) -> np.ndarray:
        t = np.arange(0.0, horizon_s + 1e-9, dt_s)
        return np.column_stack([robber[0] + 0.3 * t, np.full_like(t, robber[1])])

    return InterceptCop(Navigator(grid, planner=planner), lambda: robber, 0.5, 1.0, forecast=course)


@pytest.fixture(scope="module")
def grid_planner(grid: object) -> tuple:
    return grid, PathPlanner(grid)  # type: ignore[arg-type]


def test_the_oracle_aims_where_it_first_comes_within_reach_of_the_robber(grid_planner: tuple) -> None:
    cop = straight_cop(grid_planner)
    cop_xy = (1.0, 0.2)  # ahead of the robber in the same hallway, 7 m away
    aim = cop.intercept(cop_xy, cop.target())
    course = cop.course(cop.target(), 0.0)
    distance = cop.navigator.planner.distances_from(cop_xy)
    grid = cop.navigator.grid
    first = None
    for k, point in enumerate(course):  # the plain loop
        r, c = grid.cell_of(point)
        if distance[r, c] - cop.settings.reach <= 0.5 * k * cop.settings.dt_s:
            first = (float(point[0]), float(point[1]))
            break
    assert first is not None and aim == pytest.approx(first)
    # head-on at 0.8 m/s closing, 7 m apart less the 0.8 m reach: about 7.75 s, the robber 2.3 m on
    assert aim[0] == pytest.approx(-6.0 + 0.3 * 7.75, abs=0.2)


def test_the_oracle_drives_at_a_robber_in_sight_and_stops_to_face_a_close_one(grid_planner: tuple) -> None:
    grid, planner = grid_planner
    robber = [(-4.5, 0.2 + 1.5 * math.tan(math.radians(30.0)), 0.0)]  # 30 degrees left, 1.73 m away
    cop = InterceptCop(
        Navigator(grid, planner=planner), lambda: robber[0], 0.5, 1.0, InterceptSettings(chase_range=2.0)
    )
    pose = (-6.0, 0.2, 0.0)
    v, w = cop.command(pose)
    assert v == pytest.approx(0.5 * math.cos(math.radians(30.0)), rel=1e-9)
    assert w == pytest.approx(min(3.0 * math.radians(30.0), 1.5))  # the face gain, capped
    robber[0] = (-5.4, 0.2 - 0.1, 0.0)  # within the face range: it stops and turns
    v, w = cop.command(pose)
    assert v == 0.0 and w == pytest.approx(3.0 * math.atan2(-0.1, 0.6))
    robber[0] = (-4.5, 0.2, 0.0)  # 1.5 m ahead; without a chase range the navigator drives
    far, twin = (
        InterceptCop(
            Navigator(grid, planner=planner), lambda: robber[0], 0.5, 1.0, InterceptSettings(chase_range=0.0)
        )
        for _ in range(2)
    )
    for c in (far, twin):
        c.observe(np.zeros(grid.shape), pose)
    assert far.command(pose) == pytest.approx(twin.navigator.command(pose))
    assert far.command(pose) != pytest.approx((0.5, 0.0))  # not the chase's full speed straight on


@pytest.mark.slow
def test_the_robbers_forecast_follows_its_real_course() -> None:
    with Episode("fleming", EpisodeSettings(steps=8, scheduler="none")) as env:
        env.reset(4)
        robber = env.world.robber
        assert isinstance(robber, RandomGoalRobber)
        start = env.world.robber_pose()
        forecast = robber.forecast(start, env.world.time, 6.0, 1.0, env.world.settings.control_dt)
        real = [start[:2]]
        for _ in range(6):
            env.step(None)
            real.append(env.world.robber_pose()[:2])
    error = np.hypot(*(forecast - np.asarray(real)).T)
    assert error.max() < 0.25, error  # the physics and the cop make the real course differ a little
    assert np.hypot(*(np.asarray(real[-1]) - np.asarray(real[0]))) > 0.5  # and it did move
