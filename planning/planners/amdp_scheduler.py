"""The AMDP's stationary policy as a question scheduler (`amdp`, the grid world's)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimation.queries import QuerySet
from planning.errors import ModelError
from planning.planners.amdp import AMDPPolicy, PolicyError, load_policy
from planning.questions.interface import Decision, Scheduler, SchedulerInputs


@dataclass(eq=False)
class AMDPScheduler:
    """Asks the camera (question) the AMDP's stationary policy gives the belief's feature state (the
    paper's MAP cell and entropy bin, or the stronger AMDP's masses on the cameras' patches)."""

    queries: QuerySet
    policy: AMDPPolicy

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        index = self.policy.action(belief)
        return Decision(query=self.queries[index], index=index, sequence=(index,))


def make_amdp(inputs: SchedulerInputs) -> Scheduler:
    if inputs.model is None:
        raise ModelError("the amdp scheduler needs a policy file (SchedulerInputs.model)")
    n_cells = int(inputs.queries.p_yes.shape[1] * inputs.queries.p_yes.shape[2])
    try:
        policy = load_policy(inputs.model, n_cells, len(inputs.queries), inputs.queries.subject_maps())
    except PolicyError as err:
        raise ModelError(str(err)) from None
    made_for = policy.metadata.get("scene")
    if inputs.scene and made_for != inputs.scene:
        raise ModelError(
            f"the AMDP policy {inputs.model} was made for scene {made_for!r}, not {inputs.scene!r}"
        )
    return AMDPScheduler(inputs.queries, policy)
