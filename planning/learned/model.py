"""Checkpoints of the deep VOI estimator, and the estimator as a question scheduler.

A checkpoint is one `torch.save` file of plain tensors and JSON-able metadata, read back with
`weights_only=True`: the format and version, the network's config, the scene, grid shape, question
texts and depth it was trained for, how it was trained (data, seeds, optimiser, validation), and the
SHA-256 of its weights (`weights_sha256`). A checkpoint is verified before use: every member of its
zip archive against the archive's CRC-32, then its weights against their digest.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import torch

from planning.errors import ModelError
from planning.learned.encoding import input_images
from planning.learned.network import NetConfig, VOINet
from world.files import input_fault

CHECKPOINT_FORMAT = "deepvoi-cnn"
CHECKPOINT_VERSION = 2  # 2: the metadata carries the weights' digest; 1 (before it) is read too
DIGEST_KEY = "weights_sha256"


@dataclass(frozen=True, eq=False)
class TrainedModel:
    """A network with its metadata (`scene`, `questions`, `training`, ...)."""

    net: VOINet
    metadata: dict[str, Any]

    @property
    def config(self) -> NetConfig:
        return self.net.config

    def check_fits(
        self, scene: str, grid_shape: tuple[int, int], questions: tuple[str, ...], depth: int
    ) -> None:
        """ModelError unless the model was trained for this scene, grid, question list and depth."""
        m, c = self.metadata, self.config
        made = (m.get("scene"), tuple(c.grid_shape), tuple(m.get("questions", ())), c.depth)
        wanted = (scene, tuple(grid_shape), tuple(questions), depth)
        if made != wanted:
            names = ("scene", "grid", "questions", "depth")
            n_made, n_wanted = len(m.get("questions", ())), len(questions)
            other = f"another question list ({n_made} questions, not these {n_wanted}: see --questions)"
            diff = [
                f"{name} {a!r}, not {b!r}" if name != "questions" else other
                for name, a, b in zip(names, made, wanted, strict=True)
                if a != b
            ]
            raise ModelError(f"the model {m.get('path', '')} does not fit: it was made for {'; '.join(diff)}")


def weights_digest(state: dict[str, torch.Tensor]) -> str:
    """The SHA-256 of a network's weights: each tensor's name, dtype, shape and bytes, by name."""
    digest = hashlib.sha256()
    for name in sorted(state):
        tensor = state[name].detach().cpu().contiguous()
        digest.update(f"{name}\0{tensor.dtype}\0{tuple(tensor.shape)}\0".encode())
        digest.update(tensor.numpy().tobytes())
    return digest.hexdigest()


def save_checkpoint(stream: BinaryIO, model: TrainedModel) -> None:
    """Write the checkpoint (use `world.files.write_atomic` or a temporary file for a path)."""
    state = {k: v.detach().cpu().clone() for k, v in model.net.state_dict().items()}
    # plain JSON data only (no numpy scalars), so that a weights-only load reads it
    metadata = json.loads(json.dumps({k: v for k, v in model.metadata.items() if k != "path"}))
    metadata[DIGEST_KEY] = weights_digest(state)
    torch.save(
        {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "config": model.config.as_dict(),
            "metadata": metadata,
            "state": state,
        },
        stream,
    )


def _check_archive(path: Path) -> None:
    """ModelError unless every member of the zip archive matches its CRC-32: a damaged file is
    refused even where torch would read it (a flipped bit inside a tensor's bytes)."""
    try:
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
    except Exception as err:  # a damaged directory or header: zipfile fails in several ways
        reason = " ".join(str(err).split())[:160] or type(err).__name__
        raise ModelError(f"model file {path} is damaged: {reason}") from None
    if damaged is not None:
        raise ModelError(f"model file {path} is damaged: its member {damaged} fails its checksum (CRC-32)")


def _read_blob(path: Path) -> Any:
    """The checkpoint's contents, read weights-only; ModelError for a file that is not one. Only the
    zip format that `torch.save` writes is read: torch's older pickle format would run a pickle
    reader over any text file, with errors of every kind."""
    if not zipfile.is_zipfile(path):
        raise ModelError(f"cannot read model file {path}: it is not a checkpoint (a torch.save zip archive)")
    _check_archive(path)
    try:
        with warnings.catch_warnings():  # torch's advice about pickles is not the user's business
            warnings.simplefilter("ignore")
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise ModelError(
            f"model file {path} is not a weights-only checkpoint "
            "(it holds objects besides tensors and plain data)"
        ) from None
    except Exception as err:  # a damaged archive: torch's reader fails in many ways
        reason = " ".join(str(err).split())[:160] or type(err).__name__
        raise ModelError(f"cannot read model file {path}: {reason}") from None


def _check_metadata(path: Path, metadata: Any) -> dict[str, Any]:
    """The checkpoint's metadata, checked for the fields a model is matched by; ModelError otherwise."""
    if metadata is None:
        return {}
    if not isinstance(metadata, dict):
        raise ModelError(f"model file {path}: its metadata is a {type(metadata).__name__}, not an object")
    scene, questions = metadata.get("scene"), metadata.get("questions", [])
    if scene is not None and not isinstance(scene, str):
        raise ModelError(f"model file {path}: its metadata's scene is not a name")
    if not isinstance(questions, list | tuple) or not all(isinstance(q, str) for q in questions):
        raise ModelError(f"model file {path}: its metadata's questions are not a list of texts")
    return dict(metadata)


def _check_digest(path: Path, stored: object, state: dict[str, torch.Tensor]) -> None:
    """ModelError unless the weights are those whose digest the checkpoint stored when it was saved."""
    if not isinstance(stored, str):
        raise ModelError(f"model file {path} carries no digest of its weights ({DIGEST_KEY} in its metadata)")
    if weights_digest(state) != stored:
        raise ModelError(
            f"model file {path} is damaged: its weights do not match the digest stored when it was saved"
        )


def checkpoint_questions(path: Path | str) -> int:
    """How many questions the checkpoint at `path` scores; ModelError as `load_checkpoint`."""
    return load_checkpoint(path).config.n_questions


def load_checkpoint(path: Path | str) -> TrainedModel:
    """Read a checkpoint with `weights_only=True`; ModelError (one line) for anything else, a
    network with weights that are not finite numbers included."""
    path = Path(path)
    fault = input_fault(path)
    if fault is not None:
        raise ModelError(f"model file {path} {fault}")
    blob = _read_blob(path)
    if not isinstance(blob, dict) or blob.get("format") != CHECKPOINT_FORMAT:
        raise ModelError(f"model file {path} is not a {CHECKPOINT_FORMAT} checkpoint")
    if blob.get("version") not in (1, CHECKPOINT_VERSION):
        raise ModelError(f"model file {path} has version {blob.get('version')!r}, not {CHECKPOINT_VERSION}")
    metadata = _check_metadata(path, blob.get("metadata"))
    try:
        net = VOINet(NetConfig.from_dict(blob["config"]))
        net.load_state_dict(blob["state"])
    except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as err:
        reason = " ".join(str(err).split())[:160]
        raise ModelError(f"model file {path} does not hold a whole network: {reason}") from None
    if blob["version"] >= 2:  # version 1 was written before the digest: its archive's checksums hold
        _check_digest(path, metadata.get(DIGEST_KEY), net.state_dict())
    broken = [name for name, value in net.state_dict().items() if not torch.isfinite(value).all()]
    if broken:
        raise ModelError(f"model file {path} holds weights that are not finite numbers ({broken[0]})")
    net.eval()
    metadata["path"] = str(path)
    return TrainedModel(net, metadata)


@dataclass(eq=False)
class CNNVOI:
    """Estimated VOI (reward, regression) or preference (policy) of every question on a belief,
    in one batched call under `torch.inference_mode()`."""

    model: TrainedModel
    threads: int | None = 1  # torch's intra-op threads while scoring (None: leave torch's setting)

    def scores(self, beliefs: np.ndarray, cop_maps: np.ndarray | None = None) -> np.ndarray:
        """(B, rows, cols) or (rows, cols) -> (B, n) or (n,): VOI in nats, or policy probabilities.
        A network with a cop map takes the cop's reach (`cop_maps`, the beliefs' shape) beside them."""
        single = np.ndim(beliefs) == 2
        b = np.asarray(beliefs)[None] if single else np.asarray(beliefs)
        if self.model.config.cop_map != (cop_maps is not None):
            raise ValueError("a network with a cop map needs the cop's reach, and only it takes one")
        maps = None if cop_maps is None else (np.asarray(cop_maps)[None] if single else np.asarray(cop_maps))
        images = torch.from_numpy(input_images(b, self.model.config.encoding, maps))
        previous = torch.get_num_threads()
        if self.threads is not None:
            torch.set_num_threads(self.threads)
        try:
            with torch.inference_mode():
                values = self.model.net.scores(self.model.net(images))
        finally:
            if self.threads is not None:
                torch.set_num_threads(previous)
        result = values.double().numpy()
        return result[0] if single else result
