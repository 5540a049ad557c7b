"""The deep VOI estimator: a convolutional network that scores every question from an image of the belief.

The input encoding is the paper's (Lore et al. 2016, section 5): the belief (rows x cols, scaled to
its maximum, a grayscale image) on top, `PADDING_ROWS` rows of zeros, and an action map of
`ACTION_ROWS` rows in which the asked question's node is lit, one node per question, equally spaced
across the width. Three formulations share the convolutional trunk (10 filters of 7 x 9, 2 x 2
max-pool, 25 filters of 5 x 5, 2 x 2 max-pool):

- `reward`: (belief, question) -> 62 classes of discretised VOI (`voi_bin_edges`, or edges given in the
  config, e.g. `quantile_edges` of the training labels), two hidden layers;
- `regression`: (belief, question) -> VOI in units of `voi_scale` nats, two hidden layers;
- `policy`: belief alone -> 16-way best question, one hidden layer;
- `vector`: belief alone -> the VOI of all 16 questions at once (regression), two hidden layers.

The action map is either `nodes` (Fleming's 16 questions: `ACTION_ROWS` rows with the question's node
lit) or `sensor` (the grid world's cameras: a map as large as the belief with the camera's patch lit,
the paper's sensor map, 15 + 10 + 15 = 40 rows). Grids too small for the paper's 7 x 9 and 5 x 5
filters (the grid world's 15 x 18) use 32 and 64 filters of 3 x 3 (`SMALL_CONV1`, `SMALL_CONV2`).

With `cop_map` (a belief-only formulation), the input has a second channel beside the belief image:
the cop's reach from where it stands (`GoalChooser.reach`: exp(-travel / travel scale) of every
goal cell, zero behind walls), for labels that depend on where the cop is (the decision VOI).

The padding is as tall as the first filter, so the first layer never mixes belief and action rows;
the rows that do mix are a few at the bottom of the second layer. `VOINet.forward` computes the
belief's part once and only those bottom rows per question, which is exactly the network applied to
each question's image (`VOINet.forward_images` is that plain path, and tests hold the two equal).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from planning.learned.encoding import (
    ACTION_ROWS,
    ENCODINGS,
    N_CLASSES,
    NODE_WIDTH,
    PADDING_ROWS,
    action_maps,
    voi_bin_edges,
)

FORMULATIONS = ("reward", "regression", "policy", "vector")
BELIEF_ONLY = ("policy", "vector")  # formulations whose input is the belief alone
CONV1 = (10, 7, 9)  # filters, height, width
CONV2 = (25, 5, 5)
SMALL_CONV1 = (32, 3, 3)  # for grids too small for the paper's filters (the grid world's 15 x 18),
SMALL_CONV2 = (64, 3, 3)  # with more filters: measured better on the grid world's held-out steps
POOL = 2
ACTION_MAPS = ("nodes", "sensor")
LABELS = ("entropy", "decision")
DECISION_SCALE_S = 10.0  # s: the unit of decision VOI outputs (an answer saves up to ~20 s in Fleming)


def trunk_for(grid_shape: tuple[int, int]) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    """The paper's filters where the belief image is large enough for them, else 3 x 3 ones."""
    rows, cols = grid_shape
    return (CONV1, CONV2) if rows >= 24 and cols >= 24 else (SMALL_CONV1, SMALL_CONV2)


def _trunk_shape(
    height: int, width: int, conv1: tuple[int, int, int], conv2: tuple[int, int, int]
) -> tuple[int, int, int]:
    h = ((height - conv1[1] + 1) // POOL - conv2[1] + 1) // POOL
    w = ((width - conv1[2] + 1) // POOL - conv2[2] + 1) // POOL
    return conv2[0], h, w


def nodes_fit(n_questions: int, cols: int) -> bool:
    """Whether `n_questions` question nodes fit a `nodes` action map `cols` wide (else: sensor maps)."""
    return n_questions * NODE_WIDTH <= cols


@dataclass(frozen=True)
class NetConfig:
    """Everything that fixes the network's shape: the grid, the questions, the formulation."""

    formulation: str
    grid_shape: tuple[int, int]
    n_questions: int
    depth: int
    hidden: int = 64
    encoding: str = "max"
    conv1: tuple[int, int, int] = CONV1
    conv2: tuple[int, int, int] = CONV2
    action_map: str = "nodes"
    voi_top: float | None = None  # the reward classes' top edge (nats); None: depth ln 2
    cop_map: bool = False  # a second input channel: the cop's reach (belief-only formulations)
    labels: str = "entropy"  # what it was trained on: entropy VOI (nats) or decision VOI (seconds)
    class_edges: tuple[float, ...] | None = None  # the reward classes' edges (nats); None: `voi_bin_edges`

    def __post_init__(self) -> None:
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {self.formulation!r}; known: {', '.join(FORMULATIONS)}")
        if self.action_map not in ACTION_MAPS:
            raise ValueError(f"unknown action map {self.action_map!r}; known: {', '.join(ACTION_MAPS)}")
        rows, cols = self.grid_shape
        if min(_trunk_shape(rows, cols, self.conv1, self.conv2)[1:]) < 1:
            raise ValueError(f"the grid {self.grid_shape} is too small for the network's filters")
        if self.conv1[1] > PADDING_ROWS:
            raise ValueError(f"the first filter may be at most {PADDING_ROWS} rows tall (the padding)")
        if self.n_questions < 2:
            raise ValueError("a network chooses among at least 2 questions")
        if self.action_map == "nodes" and not nodes_fit(self.n_questions, cols):
            raise ValueError(f"{self.n_questions} question nodes do not fit an action map {cols} wide")
        if self.encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {self.encoding!r}; known: {', '.join(ENCODINGS)}")
        if self.voi_top is not None and not self.voi_top > 0.0:
            raise ValueError(f"the top VOI class edge must be positive, got {self.voi_top}")
        if self.depth < 1 or self.hidden < 1:
            raise ValueError("depth and hidden size must be positive")
        if self.labels not in LABELS:
            raise ValueError(f"unknown labels {self.labels!r}; known: {', '.join(LABELS)}")
        if self.labels == "decision" and not self.cop_map:
            raise ValueError("decision VOI depends on where the cop is: its network needs the cop map")
        if self.cop_map and self.formulation not in BELIEF_ONLY:
            raise ValueError(f"a cop map goes with a belief-only formulation ({', '.join(BELIEF_ONLY)})")
        if self.class_edges is not None:
            edges = np.asarray(self.class_edges, dtype=np.float64)
            if len(edges) != N_CLASSES + 1 or edges[0] != 0.0 or not np.all(np.diff(edges) > 0.0):
                raise ValueError(f"class edges must be {N_CLASSES + 1} increasing values from 0")

    @property
    def channels(self) -> int:
        """Input channels: the belief image, and the cop's reach where `cop_map`."""
        return 2 if self.cop_map else 1

    def edges(self) -> np.ndarray:
        """The reward classes' edges (nats): the explicit ones, else `voi_bin_edges` of the depth."""
        if self.class_edges is not None:
            return np.asarray(self.class_edges, dtype=np.float64)
        return voi_bin_edges(self.depth, top=self.voi_top)

    @property
    def voi_scale(self) -> float:
        """The unit of the network's VOI outputs: for entropy VOI the largest VOI of `depth` yes/no
        questions (nats), depth * ln 2; for decision VOI DECISION_SCALE_S seconds."""
        return DECISION_SCALE_S if self.labels == "decision" else self.depth * math.log(2.0)

    @property
    def action_rows(self) -> int:
        """Rows of the action map: ACTION_ROWS for nodes, the grid's rows for a sensor map."""
        return ACTION_ROWS if self.action_map == "nodes" else self.grid_shape[0]

    def as_dict(self) -> dict:
        d = asdict(self)
        for key in ("grid_shape", "conv1", "conv2"):
            d[key] = list(getattr(self, key))
        if self.class_edges is not None:
            d["class_edges"] = [float(e) for e in self.class_edges]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> NetConfig:
        return cls(
            formulation=str(d["formulation"]),
            grid_shape=(int(d["grid_shape"][0]), int(d["grid_shape"][1])),
            n_questions=int(d["n_questions"]),
            depth=int(d["depth"]),
            hidden=int(d["hidden"]),
            encoding=str(d.get("encoding", "max")),
            conv1=tuple(int(v) for v in d.get("conv1", CONV1)),  # type: ignore[arg-type]
            conv2=tuple(int(v) for v in d.get("conv2", CONV2)),  # type: ignore[arg-type]
            action_map=str(d.get("action_map", "nodes")),
            voi_top=None if d.get("voi_top") is None else float(d["voi_top"]),
            cop_map=bool(d.get("cop_map", False)),
            labels=str(d.get("labels", "entropy")),
            class_edges=None if d.get("class_edges") is None else tuple(float(e) for e in d["class_edges"]),
        )


def _even_floor(x: int) -> int:
    return x - x % 2


def _relu_pool(x: torch.Tensor) -> torch.Tensor:
    """ReLU then 2 x 2 max-pooling, in channels-last memory: CPU max-pooling is several times faster
    there (a one-channel convolution's output comes out in the ordinary layout)."""
    return F.max_pool2d(F.relu(x).contiguous(memory_format=torch.channels_last), POOL)


class VOINet(nn.Module):
    """The network of one formulation; `forward(images, questions)` scores questions of beliefs."""

    actions: torch.Tensor  # (n, action rows, cols): the action maps, a buffer (saved with the weights)

    def __init__(self, config: NetConfig, actions: np.ndarray | None = None) -> None:
        """`actions`: the sensor maps (n, rows, cols) of a `sensor` network (zeros until a checkpoint's
        state fills them); node maps are drawn from the configuration."""
        super().__init__()
        self.config = config
        rows, cols = config.grid_shape
        c1, c2 = config.conv1, config.conv2
        self.conv1 = nn.Conv2d(config.channels, c1[0], c1[1:])
        self.conv2 = nn.Conv2d(c1[0], c2[0], c2[1:])
        h = config.hidden
        if config.formulation in BELIEF_ONLY:
            self.feature_shape = self._trunk_shape(rows, cols)
            features = int(np.prod(self.feature_shape))
            self.first = nn.Linear(features, h)
            n = config.n_questions
            if config.formulation == "policy":
                self.head = nn.Sequential(nn.ReLU(), nn.Linear(h, n))
            else:
                self.head = nn.Sequential(nn.ReLU(), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, n))
            return
        self.feature_shape = self._trunk_shape(rows + PADDING_ROWS + config.action_rows, cols)
        self._split = self._sharing_rows(rows)
        c, fh, fw = self.feature_shape
        shared_rows = self._split[1] // POOL  # feature rows that see the belief only
        # the first fully connected layer in two parts: the features every question shares, and the rest
        self.first = nn.Linear(c * shared_rows * fw, h)
        self.first_question = nn.Linear(c * (fh - shared_rows) * fw, h, bias=False)
        outputs = N_CLASSES if config.formulation == "reward" else 1
        self.head = nn.Sequential(nn.ReLU(), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, outputs))
        if config.action_map == "nodes":
            maps = action_maps(config.n_questions, cols)
        else:
            shape = (config.n_questions, rows, cols)
            maps = np.zeros(shape, np.float32) if actions is None else np.asarray(actions, dtype=np.float32)
            if maps.shape != shape:
                raise ValueError(f"sensor maps must be {shape}, got {maps.shape}")
        self.register_buffer("actions", torch.from_numpy(maps.copy()))
        self._action_cache: tuple[tuple[int, ...], torch.Tensor] | None = None

    def _trunk_shape(self, height: int, width: int) -> tuple[int, int, int]:
        return _trunk_shape(height, width, self.config.conv1, self.config.conv2)

    def _sharing_rows(self, rows: int) -> tuple[int, int]:
        """(s1, s2): conv1 rows below s1 see no action row and rows from s1 on see no belief row; conv2
        rows below s2 see only pooled rows below s1 / 2. Both even, so pooling windows do not straddle."""
        s1 = _even_floor(rows + PADDING_ROWS - self.config.conv1[1] + 1)
        if s1 < rows:
            raise ValueError("the padding must be at least as tall as the first filter")
        s2 = _even_floor(s1 // POOL - self.config.conv2[1] + 1)
        return s1, s2

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        return _relu_pool(self.conv2(_relu_pool(self.conv1(x))))

    def forward_images(self, images: torch.Tensor) -> torch.Tensor:
        """The plain network on whole images (N, 1, H, W) -> (N, outputs): the oracle of `forward`."""
        features = self.trunk(images)
        if self.config.formulation in BELIEF_ONLY:
            return self.head(self.first(features.flatten(1)))
        shared_rows = self._split[1] // POOL
        hidden = self.first(features[:, :, :shared_rows].flatten(1))
        return self.head(hidden + self.first_question(features[:, :, shared_rows:].flatten(1)))

    def forward(self, images: torch.Tensor, questions: torch.Tensor | None = None) -> torch.Tensor:
        """`images` (B, rows, cols) from `belief_images`, or (B, 2, rows, cols) with the cop's reach as
        the second channel (`cop_map`: `input_images`). Policy: (B, n) logits; vector: (B, n) VOI in
        units of `voi_scale`. Reward and regression: (B, K, outputs) for the questions `questions`
        (B, K) (default: all n, as (B, n, outputs))."""
        x = images.unsqueeze(1) if images.ndim == 3 else images
        if x.shape[1] != self.config.channels:
            raise ValueError(f"the network takes {self.config.channels} input channel(s), got {x.shape[1]}")
        if self.config.formulation in BELIEF_ONLY:
            return self.forward_images(x)
        b, n = len(images), self.config.n_questions
        if questions is None:
            questions = torch.arange(n, device=images.device).expand(b, n)
        return self._shared(x, questions)

    def _shared(self, x: torch.Tensor, questions: torch.Tensor) -> torch.Tensor:
        s1, s2 = self._split
        b, k = questions.shape
        padded = F.pad(x, (0, 0, 0, PADDING_ROWS))
        top = _relu_pool(self.conv1(padded))[:, :, : s1 // POOL]  # conv1 rows below s1
        shared = _relu_pool(self.conv2(top))[:, :, : s2 // POOL]
        # conv2 rows from s2 on: the belief's pooled rows and the question's are summed after the
        # convolution (it is linear), so each side is convolved once, not once per pair
        lower = top[:, :, s2:]
        action_side = self._action_side(x.shape[2], x.shape[3])  # (n, C, ., W), no bias
        belief_side = self.conv2(
            F.pad(lower, (0, 0, 0, action_side.shape[2] + self.config.conv2[1] - 1 - lower.shape[2]))
        )
        mixed = belief_side.unsqueeze(1) + action_side[questions]  # (b, k, C, ., W)
        tail = _relu_pool(mixed.flatten(0, 1))  # (b k, C, rows, W)
        hidden = self.first(shared.flatten(1)).unsqueeze(1) + self.first_question(tail.flatten(1)).view(
            b, k, -1
        )
        return self.head(hidden)

    def _action_side(self, rows: int, cols: int) -> torch.Tensor:
        """conv2 (without bias) of each question's pooled conv1 rows from s1 on, which see padding and
        action rows only: independent of the belief, so kept while the weights do not change."""
        weights = (self.conv1.weight, self.conv1.bias, self.conv2.weight, self.actions)
        key = tuple(t._version for t in weights if t is not None) + tuple(id(t) for t in weights)
        if not torch.is_grad_enabled() and self._action_cache is not None and self._action_cache[0] == key:
            return self._action_cache[1]
        s1, s2 = self._split
        action_rows = self.config.action_rows
        tail_rows = rows + PADDING_ROWS + action_rows - s1
        images = torch.zeros(self.config.n_questions, 1, tail_rows, cols, device=self.actions.device)
        images[:, :, tail_rows - action_rows :] = self.actions.unsqueeze(1)
        bottom = _relu_pool(self.conv1(images))
        belief_rows = s1 // POOL - s2
        side = F.conv2d(F.pad(bottom, (0, 0, belief_rows, 0)), self.conv2.weight)
        if not torch.is_grad_enabled():
            self._action_cache = (key, side)
        return side

    def scores(self, outputs: torch.Tensor) -> torch.Tensor:
        """What a choice is made on: estimated VOI (nats), or the policy's probabilities, (B, K)."""
        return torch.softmax(outputs, -1) if self.config.formulation == "policy" else self.voi(outputs)

    def voi(self, outputs: torch.Tensor) -> torch.Tensor:
        """Estimated VOI (nats) from the outputs of `forward` (reward, regression, vector), (B, K)."""
        if self.config.formulation == "reward":
            edges = torch.as_tensor(self.config.edges(), dtype=outputs.dtype)
            centres = (edges[1:] + edges[:-1]) / 2
            return torch.softmax(outputs, dim=-1) @ centres.to(outputs.device)
        if self.config.formulation == "regression":
            return outputs.squeeze(-1) * self.config.voi_scale
        if self.config.formulation == "vector":
            return outputs * self.config.voi_scale
        raise ValueError("the policy formulation estimates no VOI")
