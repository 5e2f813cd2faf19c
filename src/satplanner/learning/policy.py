"""Torch-free inference of the trained policy: an MLP actor stored as a small ``.npz`` file.

File layout: ``hidden_<i>_w`` (in, out) and ``hidden_<i>_b`` for each hidden layer, ``action_w`` and
``action_b`` for the logits layer, and ``meta``, a JSON string with the activation, the feature
settings (``lidar_range``, ``history``) and the training configuration that produced the weights.
"""

from __future__ import annotations

import json
import zipfile
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from satplanner.errors import InputError

SHIPPED_POLICY = "rl_policy.npz"
"""File name of the shipped policy in the package's ``data/`` folder."""

_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda z: np.maximum(z, 0.0)}


class NumpyPolicy:
    """The policy network's actor in numpy: features -> logits -> argmax action."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], meta: dict[str, Any]) -> None:
        if meta.get("activation") not in _ACTIVATIONS:
            raise InputError(f"policy activation {meta.get('activation')!r} is not one of {sorted(_ACTIVATIONS)}")
        self.layers = layers
        self.meta = meta
        self._act = _ACTIVATIONS[meta["activation"]]

    @classmethod
    def load(cls, path: str | Path | None = None) -> NumpyPolicy:
        """Load a policy file; ``None`` or ``""`` loads the shipped policy."""
        if not path:
            with resources.as_file(resources.files("satplanner.learning").joinpath("data", SHIPPED_POLICY)) as p:
                return cls.load(p)
        _check_policy_file(Path(path))
        try:
            with np.load(path, allow_pickle=False) as data:
                hidden = sum(1 for k in data.files if k.endswith("_w") and k.startswith("hidden_"))
                layers = [(data[f"hidden_{i}_w"], data[f"hidden_{i}_b"]) for i in range(hidden)]
                layers.append((data["action_w"], data["action_b"]))
                meta = json.loads(str(data["meta"]))
        except (OSError, KeyError, ValueError) as exc:
            raise InputError(f"cannot read RL policy {path}: {exc}") from None
        return cls(layers, meta)

    def save(self, path: str | Path) -> None:
        """Write the policy in the file layout above (float32 weights)."""
        arrays: dict[str, np.ndarray] = {}
        for i, (w, b) in enumerate(self.layers[:-1]):
            arrays[f"hidden_{i}_w"], arrays[f"hidden_{i}_b"] = w.astype(np.float32), b.astype(np.float32)
        arrays["action_w"], arrays["action_b"] = (a.astype(np.float32) for a in self.layers[-1])
        np.savez_compressed(path, meta=np.array(json.dumps(self.meta, sort_keys=True)), **arrays)

    def logits(self, features: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Action logits for one feature vector (or a batch, one per row), in float64."""
        z = np.asarray(features, dtype=np.float64)
        for w, b in self.layers[:-1]:
            z = self._act(z @ w.astype(np.float64) + b)
        w, b = self.layers[-1]
        out: npt.NDArray[np.float64] = z @ w.astype(np.float64) + b
        return out

    def act(self, features: npt.ArrayLike) -> int:
        """The deterministic action: argmax of the logits (lowest index on ties)."""
        return int(np.argmax(self.logits(features)))


MAX_POLICY_BYTES = 64 * 2**20
"""The most a policy file may unpack to (the shipped one is far below; a bigger one is not a policy)."""


def _check_policy_file(path: Path) -> None:
    """InputError unless ``path`` is a regular file holding a zip archive (an ``.npz``) of at most 64 MB unpacked.

    Checked before numpy opens it: a FIFO would hang the read, a device or a decompression bomb
    would fill the memory, and any other file is named as not a policy instead of with numpy's words.
    """
    try:
        if not path.is_file():
            raise InputError(f"RL policy {path} is not a regular file")
        if not zipfile.is_zipfile(path):
            raise InputError(f"RL policy {path} is not a policy file (an .npz archive)")
        with zipfile.ZipFile(path) as archive:
            unpacked = sum(info.file_size for info in archive.infolist())
    except (OSError, zipfile.BadZipFile) as exc:
        raise InputError(f"cannot read RL policy {path}: {exc}") from None
    if unpacked > MAX_POLICY_BYTES:
        raise InputError(f"RL policy {path} unpacks to {unpacked:,} bytes, more than a policy holds (64 MB)")
