"""The AMDP baseline: features, value iteration against hand-solved MDPs, the learned policy and its file."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from planning.amdp import (
    AMDPSettings,
    BeliefFeatures,
    PolicyError,
    load_policy,
    reward_matrix,
    solve,
    transition_counts,
    value_iteration,
)


def test_features_are_the_map_cell_and_the_entropy_bin() -> None:
    f = BeliefFeatures(n_cells=270, entropy_bins=100)
    assert f.n_states == 27_000 and math.isclose(f.max_entropy, math.log(270))
    uniform = np.full((15, 18), 1 / 270)
    assert f.state(uniform) == 0 * 100 + 99  # the first cell on ties, the top bin
    sure = np.zeros((15, 18))
    sure[2, 3] = 1.0
    assert f.state(sure) == (2 * 18 + 3) * 100 + 0
    two = np.zeros((15, 18))
    two[0, 5], two[1, 0] = 0.25, 0.75  # entropy 0.5623 nats: bin floor(0.5623 / ln 270 * 100) = 10
    assert f.state(two) == 18 * 100 + 10
    assert f.states(np.stack([uniform, sure, two])).tolist() == [99, 3900, 1810]


def test_value_iteration_solves_a_hand_made_mdp() -> None:
    # two states; action 0 stays, action 1 switches. R[stay] = (1, 0), R[switch] = (0, 2), discount 1/2:
    # V(0) = 1 + V(0)/2 = 2 by staying, V(1) = 2 + V(0)/2 = 3 by switching (checked: switching from 0
    # gives V(1)/2 = 1.5 < 2, staying in 1 gives V(1)/2 = 1.5 < 3)
    stay = sp.csr_matrix(np.eye(2))
    switch = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    rewards = np.array([[1.0, 0.0], [0.0, 2.0]])
    known = np.ones((2, 2), dtype=bool)
    settings = AMDPSettings(discount=0.5)
    value, q, iterations = value_iteration([stay, switch], rewards, known, settings)
    assert np.allclose(value, [2.0, 3.0], atol=1e-9)
    assert q.argmax(axis=0).tolist() == [0, 1]
    assert np.allclose(q, [[2.0, 1.5], [1.5, 3.0]], atol=1e-9)
    assert iterations > 1
    # an action never tried in a state is never chosen there, and a state with no action is worth 0
    known[1, 1] = False
    value, q, _ = value_iteration([stay, switch], rewards, known, settings)
    assert q[1, 1] == -np.inf and np.allclose(value, [2.0, 0.0], atol=1e-9)


def test_a_stochastic_action_against_its_closed_form() -> None:
    # one state worth the solution of V = r + g (p V + (1 - p) * 0) with an absorbing zero state
    p, r, g = 0.7, 1.5, 0.1
    move = sp.csr_matrix(np.array([[p, 1 - p], [0.0, 1.0]]))
    value, _, _ = value_iteration(
        [move], np.array([[r, 0.0]]), np.ones((1, 2), bool), AMDPSettings(discount=g)
    )
    assert math.isclose(value[0], r / (1 - g * p), rel_tol=1e-9)


def test_solve_learns_counts_and_the_papers_rewards() -> None:
    f = BeliefFeatures(n_cells=2, entropy_bins=4)  # bins of ln 2 / 4; states cell * 4 + bin
    # from state 3 (cell 0, top bin): action 0 goes down to bin 1 twice, action 1 stays in bin 3 once
    states, actions, nxt = [3, 3, 3], [0, 0, 1], [1, 1, 3]
    counts = transition_counts(np.array(states), np.array(actions), np.array(nxt), f.n_states, 2)
    assert counts[0][3, 1] == 2 and counts[1][3, 3] == 1 and counts[0].sum() == 2
    s = AMDPSettings(gain=1.0, penalty=1.0, discount=0.1)
    policy = solve(np.array(states), np.array(actions), np.array(nxt), f, 2, s, metadata={"scene": "test"})
    h = f.bin_entropy()
    # lower entropy earns 1 / H'^2, the same bin costs 1 / H'^2: action 0 wins from state 3
    assert policy.actions[3] == 0 and policy.learned[3] and not policy.learned[0]
    # each observed move's reward, against the hand computation (the same bin is a cost, not a gain)
    assert math.isclose(reward_matrix(counts[0], f, s)[3, 1], 1 / h[1] ** 2)
    assert math.isclose(reward_matrix(counts[1], f, s)[3, 3], -1 / h[3] ** 2)
    # unseen states take the nearest seen bin of the same cell, else the most chosen action
    assert policy.actions[:4].tolist() == [0, 0, 0, 0] and policy.actions[4:].tolist() == [0, 0, 0, 0]
    assert policy.metadata["transitions"] == 3 and policy.metadata["learned_states"] == 1


def test_the_policy_file_round_trips_and_refuses_what_does_not_fit(tmp_path: Path) -> None:
    f = BeliefFeatures(n_cells=6, entropy_bins=3)
    rng = np.random.default_rng(0)
    s, a, t = rng.integers(0, 18, 200), rng.integers(0, 4, 200), rng.integers(0, 18, 200)
    policy = solve(s, a, t, f, 4, metadata={"scene": "test"})
    path = tmp_path / "p.npz"
    buffer = io.BytesIO()
    policy.write(buffer)
    path.write_bytes(buffer.getvalue())
    again = load_policy(path, n_cells=6, n_actions=4)
    assert np.array_equal(again.actions, policy.actions) and again.metadata["scene"] == "test"
    belief = np.full((2, 3), 1 / 6)
    assert again.action(belief) == policy.actions[f.state(belief)]
    with pytest.raises(PolicyError, match="made for 6 cells"):
        load_policy(path, n_cells=270, n_actions=4)
    with pytest.raises(PolicyError, match="actions"):
        load_policy(path, n_cells=6, n_actions=2)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a policy")
    with pytest.raises(PolicyError, match="cannot read"):
        load_policy(junk, 6, 4)
    with pytest.raises(PolicyError, match="does not exist"):
        load_policy(tmp_path / "none.npz", 6, 4)


def test_the_amdp_scheduler_asks_the_policys_camera(tmp_path: Path) -> None:
    from estimation.queries import Query, QuerySet
    from planning.errors import ModelError
    from planning.schedulers import SchedulerInputs, make_scheduler

    f = BeliefFeatures(n_cells=6, entropy_bins=3)
    rng = np.random.default_rng(1)
    policy = solve(rng.integers(0, 18, 300), rng.integers(0, 2, 300), rng.integers(0, 18, 300), f, 2,
                   metadata={"scene": "field"})  # fmt: skip
    path = tmp_path / "p.npz"
    with path.open("wb") as out:
        policy.write(out)
    queries = QuerySet.of([Query(f"camera {k}", np.full((2, 3), 0.5)) for k in range(2)])
    scheduler = make_scheduler("amdp", SchedulerInputs(queries, scene="field", model=str(path)))
    for _ in range(5):
        belief = rng.random((2, 3))
        belief /= belief.sum()
        decision = scheduler.select(belief)
        assert decision is not None and decision.index == policy.actions[f.state(belief)]
    with pytest.raises(ModelError, match="made for scene 'field'"):
        make_scheduler("amdp", SchedulerInputs(queries, scene="fleming", model=str(path)))
