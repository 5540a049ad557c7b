"""The deep VOI estimator as a question scheduler: `cnn` (trained on entropy VOI, the paper's) and
`cnn-decision` (trained on decision VOI; it reads the cop's reach as well)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from estimation.queries import QuerySet
from planning.errors import ModelError
from planning.learned.model import CNNVOI, load_checkpoint
from planning.questions.context import SearchContext
from planning.questions.interface import Decision, Scheduler, SchedulerInputs


@dataclass(eq=False)
class CNNScheduler:
    """Asks the question the network scores highest. With the reward or regression formulation the
    score is an estimated VOI, so nothing is asked when no question's estimate exceeds `cost`; the
    policy formulation gives preferences only and always asks."""

    queries: QuerySet
    estimator: CNNVOI
    cost: float = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        pass

    # the cop's side of the search: a network trained on decision VOI reads the cop's reach from it
    search: SearchContext | None = None

    def select(self, belief: np.ndarray) -> Decision | None:
        if self.search is None:
            scores = self.estimator.scores(belief)
        else:
            reach = self.search.chooser.reach(self.search.cop_pose()[:2])
            scores = self.estimator.scores(belief, reach)
        index = int(np.argmax(scores))
        policy = self.estimator.model.config.formulation == "policy"
        if not policy and not scores[index] > self.cost:
            return None
        voi = math.nan if policy else float(scores[index])
        unit = "s" if self.estimator.model.config.labels == "decision" else "nats"  # seconds saved, or nats
        return Decision(
            query=self.queries[index], index=index, voi=voi, sequence=(index,), scores=scores, voi_unit=unit
        )


def make_cnn(inputs: SchedulerInputs, labels: str = "entropy") -> Scheduler:
    """The deep VOI estimator: `labels` 'entropy' (the paper's, `cnn`, at the horizon's depth) or
    'decision' (`cnn-decision`: trained on decision VOI, it reads the cop's reach as well)."""
    name = "cnn" if labels == "entropy" else "cnn-decision"
    search = None if labels == "entropy" else inputs.search_of(f"the {name} scheduler")
    if inputs.model is None:
        raise ModelError(f"the {name} scheduler needs a model file (SchedulerInputs.model)")
    cost = inputs.single_cost(f"the {name} scheduler")
    model = load_checkpoint(inputs.model)
    if model.config.labels != labels:
        other = "cnn-decision" if model.config.labels == "decision" else "cnn"
        raise ModelError(
            f"the model {inputs.model} was trained on {model.config.labels} VOI: "
            f"it is the {other} scheduler's, not the {name} scheduler's"
        )
    grid_shape = (int(inputs.queries.p_yes.shape[1]), int(inputs.queries.p_yes.shape[2]))
    depth = inputs.depth if labels == "entropy" else model.config.depth  # decision VOI has no horizon
    model.check_fits(inputs.scene, grid_shape, tuple(inputs.queries.texts), depth)
    if model.config.formulation == "policy" and cost > 0.0:
        raise ModelError(
            f"the model {inputs.model} is a policy network: it has no VOI to weigh a question cost against"
        )
    return CNNScheduler(inputs.queries, CNNVOI(model), cost, search)


def make_cnn_decision(inputs: SchedulerInputs) -> Scheduler:
    return make_cnn(inputs, labels="decision")
