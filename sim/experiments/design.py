"""The grid-world study's design: the look-ahead, the data runs' rates, the seeds and each stage's size."""

from __future__ import annotations

from dataclasses import dataclass

DEPTH = 4  # the paper's look-ahead: VOI 4 time steps ahead
FALSE_ALARM_RANGE = (0.10, 0.20)  # the data runs' false-alarm rates: 15 +/- 5 %
FRACTIONS = (0.4, 0.6, 0.8, 1.0)
# chosen on the validation episodes of the data (docs/RESULTS.md): 128 hidden units, soft policy labels
# (near-ties share the label), reward classes over [0, 1 nat] (the largest depth-4 VOI seen is 0.84)
HIDDEN = 128
LABEL_TEMPERATURE = 0.02
VOI_TOP = 1.0
DATA_SEEDS_FROM = 1000  # dataset episodes
AMDP_SEEDS_FROM = 2000  # AMDP exploration episodes (both AMDPs)
# the stronger AMDP: bins of the mass on each camera's patch (inner edges), its discount, and the share
# of random cameras while it explores on its own policy's beliefs; set before any run, not tuned
MASS_EDGES = (0.02, 0.08, 0.2, 0.4, 0.7)
MASS_DISCOUNT = 0.5
MASS_EPSILON = 0.2
# the learning stage's split by episode: a quarter for validation, a quarter held out (the tables)
VALIDATION = 0.25
TEST = 0.25
SPLIT_SEED = 0
# closed-loop runs use seeds 0, 1, ...: never used for data or for the AMDP
SCHEDULERS = (
    "cnn_policy",
    "cnn_reward",
    "amdp",
    "amdp_mass",
    "most_mass",
    "uncertain",
    "exact",
    "random",
)
PAIRS = (
    ("cnn_policy", "exact"),
    ("cnn_policy", "most_mass"),
    ("cnn_policy", "amdp_mass"),
    ("cnn_policy", "amdp"),
    ("cnn_reward", "amdp"),
    ("amdp_mass", "amdp"),
    ("amdp_mass", "most_mass"),
    ("most_mass", "exact"),
    ("amdp", "random"),
)
PAPER = {
    "policy_accuracy": "policy learning slightly better than reward learning (figure 'degrade')",
    "confusions": "most errors confuse camera 5 and camera 6",
    "degradation": "accuracy decreases slightly with less data; policy learning degrades less",
    "closed_loop": "the CNN's entropy and MAP error are lower than the AMDP's over 500 steps",
}


@dataclass(frozen=True)
class Sizes:
    """How big each stage is: the full study, or the quick smoke run."""

    data_episodes: int = 20
    data_steps: int = 500  # 20 x 500 = the paper's 10,000 time steps
    amdp_episodes: int = 200
    amdp_steps: int = 500
    amdp_rounds: int = 4  # the stronger AMDP's exploration rounds (amdp_episodes shared among them)
    loop_seeds: int = 40
    loop_steps: int = 500
    max_epochs: int = 40
    patience: int = 6


QUICK = Sizes(
    data_episodes=4,
    data_steps=40,
    amdp_episodes=4,
    amdp_steps=60,
    amdp_rounds=2,
    loop_seeds=2,
    loop_steps=30,
    max_epochs=2,
    patience=1,
)
