"""The AMDP baseline: features, value iteration against hand-solved MDPs, the learned policy and its file."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from planning.planners.amdp import (
    AMDPSettings,
    BeliefFeatures,
    MassFeatures,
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
    from planning.questions.interface import SchedulerInputs
    from planning.registry import make_scheduler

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


def two_patches() -> np.ndarray:
    """Subject maps on a 2 x 3 grid: camera 0 sees the left column, camera 1 the two right cells below."""
    maps = np.zeros((2, 2, 3))
    maps[0, :, 0] = 1.0
    maps[1, 1, 1:] = 1.0
    return maps


def test_mass_features_are_the_bins_of_each_patchs_mass() -> None:
    f = MassFeatures(two_patches(), edges=(0.1, 0.5))  # bins [0, 0.1), [0.1, 0.5), [0.5, 1]
    assert f.n_bins == 3 and f.n_states == 9 and f.n_cells == 6
    belief = np.array([[0.3, 0.05, 0.05], [0.3, 0.2, 0.1]])  # masses: camera 0 0.6, camera 1 0.3
    assert f.masses(belief) == pytest.approx([0.6, 0.3])
    assert f.bins(belief).tolist() == [2, 1]
    assert f.state(belief) == 2 + 1 * 3
    edge = np.array([[0.05, 0.45, 0.0], [0.05, 0.25, 0.2]])  # camera 0 0.1 (the edge: bin 1), camera 1 0.45
    corner = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])  # no mass on either patch: state 0
    assert f.states(np.stack([belief, edge, corner])).tolist() == [5, 1 + 3, 0]
    with pytest.raises(ValueError, match="rise strictly"):
        MassFeatures(two_patches(), edges=(0.5, 0.1))


def test_the_stronger_amdp_learns_the_mean_entropy_decrease() -> None:
    f = MassFeatures(two_patches(), edges=(0.5,))  # 4 states: bin of camera 0 + 2 * bin of camera 1
    # from state 0, camera 0 twice (decreases 0.4 and 0.2: mean 0.3, both to state 1), camera 1 once
    # (decrease -0.1, to state 2); from state 1 camera 1 once (0.5, to state 3)
    states, actions, nxt = np.array([0, 0, 0, 1]), np.array([0, 0, 1, 1]), np.array([1, 1, 2, 3])
    decrease = np.array([0.4, 0.2, -0.1, 0.5])
    settings = AMDPSettings(discount=0.5, reward="entropy-decrease")
    policy = solve(states, actions, nxt, f, 2, settings, metadata={"scene": "test"}, decrease=decrease)
    # Q(1, camera 1) = 0.5 (state 3 has no action: worth 0); Q(0, camera 0) = 0.3 + 0.5 * 0.5 = 0.55,
    # Q(0, camera 1) = -0.1 + 0.5 * V(2) = -0.1: camera 0 from state 0, camera 1 from state 1
    assert policy.actions[0] == 0 and policy.actions[1] == 1
    assert policy.learned.tolist() == [True, True, False, False]
    # unseen states copy the seen state nearest in bins: 2 (bins 0, 1) is 1 from state 0 and 2 from
    # state 1 (bins 1, 0); 3 (bins 1, 1) is 1 from state 1
    assert policy.actions[2] == policy.actions[0] and policy.actions[3] == policy.actions[1]
    with pytest.raises(ValueError, match="entropy decrease"):
        solve(states, actions, nxt, f, 2, settings)
    with pytest.raises(ValueError, match="MAP-cell and entropy-bin"):
        solve(states, actions, nxt, f, 2, AMDPSettings(), decrease=decrease)


def test_either_policy_file_loads_and_anything_else_is_refused(tmp_path: Path) -> None:
    f = MassFeatures(two_patches(), edges=(0.5,))
    rng = np.random.default_rng(2)
    s, a, t = rng.integers(0, 4, 50), rng.integers(0, 2, 50), rng.integers(0, 4, 50)
    settings = AMDPSettings(discount=0.5, reward="entropy-decrease")
    policy = solve(s, a, t, f, 2, settings, metadata={"scene": "test"}, decrease=rng.normal(size=50))
    path = tmp_path / "mass.npz"
    with path.open("wb") as out:
        policy.write(out)
    again = load_policy(path, n_cells=6, n_actions=2, maps=two_patches())
    assert isinstance(again.features, MassFeatures) and np.array_equal(again.actions, policy.actions)
    assert again.features.edges == (0.5,) and again.metadata["settings"]["reward"] == "entropy-decrease"
    with pytest.raises(PolicyError, match="other cameras' patches"):
        load_policy(path, 6, 2, maps=two_patches()[::-1])
    with pytest.raises(PolicyError, match="made for 2 cameras"):
        load_policy(path, 6, 3)
    other = tmp_path / "other.npz"  # an archive, but neither kind of policy
    np.savez(other, actions=np.zeros(4, np.int16), learned=np.ones(4, bool), metadata=np.array("{}"))
    with pytest.raises(PolicyError, match="is not a deepvoi-amdp-policy"):
        load_policy(other, 6, 2)
    shipped = Path(__file__).resolve().parent.parent / "assets/models/gridworld_amdp.npz"
    faithful = load_policy(shipped, 270, 6)  # a file from before the stronger AMDP names no kind
    assert isinstance(faithful.features, BeliefFeatures) and faithful.features.n_states == 27_000
