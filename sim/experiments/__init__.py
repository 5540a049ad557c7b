"""`python -m sim.experiments gridworld --json`: the paper's grid-world study, end to end.

1. Data (section 4): episodes of the grid world with each camera's false-alarm rate drawn from
   15 +/- 5 % per episode, driven in turn by exact VOI (4 steps ahead) and by random cameras; at every
   step the belief and the exact VOI of all six cameras, myopic and 4 steps ahead.
2. Policy and reward learning (section 5.1): the CNN trained on half of the episodes, early stopping
   on a quarter, best-camera accuracy against exact VOI on the last quarter (held out); the
   confusions between cameras; the same for 0.4, 0.6, 0.8 and 1.0 of the training and validation data.
3. The AMDP (section 5.2): an MDP over (MAP cell, entropy bin) learned from random-camera episodes
   under the scene's rates, solved by value iteration (discount 0.1).
4. Closed loop: 500-step runs with the CNN (policy and reward), AMDP, exact VOI and random
   schedulers on the scene's rates, the same seeds for each: mean entropy and MAP error with 95 %
   intervals over seeds, their course over time and the MAP error's distribution (PNG figures).

Everything is a pure function of the seeds. `--quick` is a smoke run of every stage at a small size.
Every stage's episodes go through the sweep runner: local workers (`--workers`) or Ray (`--ray`).
"""
