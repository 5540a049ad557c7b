"""`python -m sim.experiments gridworld --json`: the paper's grid-world study, end to end.

1. Data (section 4): episodes of the grid world with each camera's false-alarm rate drawn from
   15 +/- 5 % per episode, driven in turn by exact VOI (4 steps ahead) and by random cameras; at every
   step the belief and the exact VOI of all six cameras, myopic and 4 steps ahead.
2. Policy and reward learning (section 5.1): the CNN trained on half of the episodes, early stopping
   on a quarter, best-camera accuracy against exact VOI on the last quarter (held out); the
   confusions between cameras; the same for 0.4, 0.6, 0.8 and 1.0 of the training and validation data.
3. The AMDPs (section 5.2): the paper's, an MDP over (MAP cell, entropy bin) learned from random-camera
   episodes under the scene's rates, solved by value iteration (discount 0.1); and a stronger one over
   the belief mass on each camera's patch, rewarded by the entropy decrease, explored in rounds on its
   own policy's beliefs.
4. Decision agreement on the held-out episodes' distinct beliefs: the networks, both AMDPs and the
   baselines (constant, most-mass, uncertain, random) against exact VOI, regret normalised by the
   spread of the cameras' VOI included.
5. Closed loop: 500-step runs with the CNN (policy and reward), both AMDPs, most-mass, uncertain, exact
   VOI and random schedulers on the scene's rates, the same seeds for each: mean entropy and MAP error
   with 95 % intervals over seeds, paired differences with sign tests, their course over time and the
   MAP error's distribution (PNG figures).

Everything is a pure function of the seeds. `--quick` is a smoke run of every stage at a small size;
`--stages` reruns some stages and keeps the others' results.
Every stage's episodes go through the sweep runner: local workers (`--workers`) or Ray (`--ray`).
"""
