"""What the deep VOI estimator reads and is trained toward: the belief as an image (its encodings), the
action map that names a question, and the discretised VOI labels of reward learning (Lore et al. 2016,
section 5; planning/learned/network.py is the network that reads them)."""

from __future__ import annotations

import math

import numpy as np

PADDING_ROWS = 10
ACTION_ROWS = 8
NODE_WIDTH = 6  # columns lit per question node in the action map
N_CLASSES = 62  # the paper's discretisation of VOI for reward learning


def voi_bin_edges(depth: int, n_classes: int = N_CLASSES, top: float | None = None) -> np.ndarray:
    """The reward formulation's class edges (nats): top (k / n)^2 for k = 0..n, finer near zero, where
    most VOI lies; `top` is the largest VOI of `depth` yes/no questions, depth ln 2, unless a tighter
    bound is given. Class k holds VOI in [edge k, edge k+1); the top class also holds all above."""
    scale = depth * math.log(2.0) if top is None else top
    return scale * (np.arange(n_classes + 1) / n_classes) ** 2


def voi_classes(
    voi: np.ndarray, depth: int, top: float | None = None, edges: np.ndarray | None = None
) -> np.ndarray:
    """The class index of each VOI value (of `edges`, default `voi_bin_edges(depth, top=top)`)."""
    edges = voi_bin_edges(depth, top=top) if edges is None else np.asarray(edges)
    return np.clip(np.searchsorted(edges, voi, side="right") - 1, 0, N_CLASSES - 1)


def quantile_edges(voi: np.ndarray, n_classes: int = N_CLASSES) -> np.ndarray:
    """Class edges (nats) that share the VOI values `voi` equally among the classes: 0, the
    1/n .. (n-1)/n quantiles, and the largest value; raised where needed to increase strictly (many
    equal values share one class, the next classes start just above them)."""
    v = np.asarray(voi, dtype=np.float64).ravel()
    if v.size == 0 or not np.all(np.isfinite(v)) or v.min() < 0.0 or not v.max() > 0.0:
        raise ValueError("quantile edges need finite, non-negative VOI values, some positive")
    edges = np.concatenate([[0.0], np.quantile(v, np.arange(1, n_classes) / n_classes), [v.max()]])
    step = v.max() * 1e-9
    for k in range(1, len(edges)):
        edges[k] = max(edges[k], edges[k - 1] + step)
    return edges


def two_hot(voi: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(..., n_classes) target distributions over the classes of `edges`: each VOI split between the
    two classes whose centres bracket it, so that the distribution's mean over the centres is the VOI
    itself (all on the first or last class outside the centres' range)."""
    centres = (edges[1:] + edges[:-1]) / 2
    v = np.clip(np.asarray(voi, dtype=np.float64), centres[0], centres[-1])
    upper = np.clip(np.searchsorted(centres, v, side="right"), 1, len(centres) - 1)
    lower = upper - 1
    w_upper = (v - centres[lower]) / (centres[upper] - centres[lower])
    out = np.zeros((*v.shape, len(centres)))
    np.put_along_axis(out, lower[..., None], (1.0 - w_upper)[..., None], axis=-1)
    np.put_along_axis(out, upper[..., None], w_upper[..., None], axis=-1)
    return out


ENCODINGS = ("max", "density", "log")
LOG_FLOOR = 1e-6  # the log image's floor, relative to the uniform belief's probability per cell


def belief_images(beliefs: np.ndarray, encoding: str = "max") -> np.ndarray:
    """(B, rows, cols) beliefs -> (B, rows, cols) float32 images. 'max': each scaled to its maximum
    (the paper's grayscale image); 'density': probability per cell relative to the uniform belief
    (p x cells), in which the mass of any region is a linear function of the image; 'log': the
    density's logarithm from LOG_FLOOR up, scaled so that the floor is 0 and the uniform belief 1,
    which shows the small masses that decide the value of a question about a far room."""
    b = np.asarray(beliefs, dtype=np.float32)
    if b.ndim != 3 or not np.all(np.isfinite(b)) or b.min() < 0.0:
        raise ValueError("beliefs must be (B, rows, cols), finite and non-negative")
    if encoding == "max":
        scale = b.reshape(len(b), -1).max(axis=1)
    elif encoding in ("density", "log"):
        scale = b.reshape(len(b), -1).sum(axis=1, dtype=np.float64).astype(np.float32) / b[0].size
    else:
        raise ValueError(f"unknown encoding {encoding!r}; known: {', '.join(ENCODINGS)}")
    if not np.all(scale > 0.0):
        raise ValueError("every belief must have positive mass")
    images = b / scale[:, None, None]
    if encoding == "log":
        floor = np.float32(np.log(LOG_FLOOR))
        return (np.log(np.maximum(images, LOG_FLOOR)) - floor) / -floor
    return images


def input_images(beliefs: np.ndarray, encoding: str, cop_maps: np.ndarray | None = None) -> np.ndarray:
    """The network's input: `belief_images` (B, rows, cols), or with `cop_maps` (B, rows, cols) of the
    cop's reach in [0, 1] the two channels stacked, (B, 2, rows, cols)."""
    images = belief_images(beliefs, encoding)
    if cop_maps is None:
        return images
    maps = np.asarray(cop_maps, dtype=np.float32)
    if maps.shape != images.shape or not np.all(np.isfinite(maps)):
        raise ValueError(
            f"cop maps must be finite and of the beliefs' shape {images.shape}, got {maps.shape}"
        )
    return np.stack([images, maps], axis=1)


def action_maps(n_questions: int, cols: int) -> np.ndarray:
    """(n, ACTION_ROWS, cols): map q has question q's node lit (NODE_WIDTH columns, all rows), the
    nodes' centres equally spaced across the width."""
    maps = np.zeros((n_questions, ACTION_ROWS, cols), dtype=np.float32)
    for q in range(n_questions):
        centre = (q + 0.5) * cols / n_questions
        start = round(centre - NODE_WIDTH / 2)
        maps[q, :, start : start + NODE_WIDTH] = 1.0
    return maps


def question_images(beliefs: np.ndarray, actions: int | np.ndarray, encoding: str = "max") -> np.ndarray:
    """The paper's input: (B, n, rows + PADDING_ROWS + action rows, cols), one image per question.
    `actions` is the number of questions (node maps) or the (n, rows', cols) action maps themselves."""
    images = belief_images(beliefs, encoding)
    b, rows, cols = images.shape
    maps = action_maps(actions, cols) if isinstance(actions, int) else np.asarray(actions, dtype=np.float32)
    n, action_rows = maps.shape[:2]
    out = np.zeros((b, n, rows + PADDING_ROWS + action_rows, cols), dtype=np.float32)
    out[:, :, :rows] = images[:, None]
    out[:, :, rows + PADDING_ROWS :] = maps[None]
    return out
