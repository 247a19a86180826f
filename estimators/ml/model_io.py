"""Saved models: ``NAME.npz`` (weights and scalers) + ``NAME.json`` (everything else).

``NAME.npz`` (numpy, ``allow_pickle=False``): ``layer<i>.weight`` and ``layer<i>.bias`` of each
Linear layer in order (float64), ``x_mean``, ``x_std`` (input scaler, after the log of the
gains), ``y_mean``, ``y_std`` (target scaler).

``NAME.json``: ``format`` (``ml-model/1``), ``feature_names`` (what the feature code computes),
``inputs`` (the network's inputs, in order), ``log_features``,
``feature_definition`` (:data:`~estimators.ml.features.FEATURE_DEFINITION`), ``targets``,
``architecture``, ``activation``, ``train_config``, ``train_loss``, ``info`` (the CV table, the
training metrics, the feature range of the training set and the dataset's provenance: its
spec, counts, FMU GUID), ``torch_version`` and ``weights_sha256`` (of the npz file).

Loading rebuilds the same torch network from the arrays: predictions after a save/load round
trip are identical to the saved model's.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.record import to_json

from .features import FEATURE_DEFINITION, FEATURE_NAMES
from .network import (
    DTYPE, LOG_FEATURES, SPECTRAL_FEATURES, TARGET_NAMES, Architecture, FeatureSet, Scaler,
    TrainConfig, TrainedNetwork, build_mlp,
)
from .prior_features import PRIOR_FEATURE_DEFINITION, PRIOR_FEATURE_NAMES, PRIOR_LOG_FEATURES

#: The every-well network's features (:mod:`estimators.ml.prior_features`).
PRIOR_FEATURES = FeatureSet(PRIOR_FEATURE_NAMES, PRIOR_LOG_FEATURES)
#: The feature sets this code computes, and the definition saved with each.
FEATURE_SETS = {FEATURE_NAMES: (SPECTRAL_FEATURES, FEATURE_DEFINITION),
                PRIOR_FEATURE_NAMES: (PRIOR_FEATURES, PRIOR_FEATURE_DEFINITION)}

MODEL_FORMAT = "ml-model/1"
MODELS_DIR = Path(__file__).resolve().parent / "models"


#: The stem of the model a folder holds (``ml-study --well WELL --out DIR --ship``: DIR/model).
SHIPPED_NAME = "model"


def _stem(path: str | os.PathLike) -> Path:
    p = Path(path)
    return p.with_suffix("") if p.suffix in (".npz", ".json") else p


def model_stem(path: str | os.PathLike) -> Path:
    """The stem of a model named by ``path``: a stem (``DIR/nn`` for ``DIR/nn.json`` and
    ``DIR/nn.npz``), either file, or a folder holding one model as ``model.json``/``model.npz``
    (what ``ml-study --well ... --ship`` writes). The one rule every caller uses."""
    p = Path(path)
    return _stem(p / SHIPPED_NAME if p.is_dir() else p)


def save_model(model: TrainedNetwork, path: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``PATH.npz`` and ``PATH.json`` (a suffix .npz/.json on ``path`` is dropped)."""
    stem = _stem(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    linears = [m for m in model.net if isinstance(m, torch.nn.Linear)]
    for i, lin in enumerate(linears):
        arrays[f"layer{i}.weight"] = lin.weight.detach().numpy().copy()
        arrays[f"layer{i}.bias"] = lin.bias.detach().numpy().copy()
    arrays.update(x_mean=model.x_scaler.mean, x_std=model.x_scaler.std,
                  y_mean=model.y_scaler.mean, y_std=model.y_scaler.std)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # a merged network's block-diagonal zeros
    data = buf.getvalue()
    npz = stem.with_suffix(".npz")
    npz.write_bytes(data)
    doc = {
        "format": MODEL_FORMAT,
        "feature_names": list(model.features.names),
        "inputs": list(model.inputs),
        "log_features": list(model.features.log),
        "feature_definition": FEATURE_SETS[model.features.names][1],
        "given": list(model.given),
        "targets": list(model.targets),
        "log_targets": model.log_targets,
        "architecture": model.architecture.to_dict(),
        "activation": "sigmoid (hidden layers), linear output",
        "train_config": model.config.to_dict(),
        "train_loss": model.train_loss,
        "train_time_s": model.train_time,
        "torch_version": torch.__version__,
        "weights_file": npz.name,
        "weights_sha256": hashlib.sha256(data).hexdigest(),
        "info": model.info,
    }
    js = stem.with_suffix(".json")
    js.write_text(to_json(doc, indent=2, allow_nan=True) + "\n")
    return npz, js


def load_model(path: str | os.PathLike) -> TrainedNetwork:
    """Read a model written by :func:`save_model` (``PATH``, ``PATH.npz`` or ``PATH.json``)."""
    stem = _stem(path)
    js, npz = stem.with_suffix(".json"), stem.with_suffix(".npz")
    if not js.is_file() or not npz.is_file():
        raise FileNotFoundError(f"no model at {stem} (need {js.name} and {npz.name})")
    doc: dict[str, Any] = json.loads(js.read_text())
    if doc.get("format") != MODEL_FORMAT:
        raise ValueError(f"{js}: not an {MODEL_FORMAT} file")
    inputs = tuple(doc.get("inputs", ()))
    known = FEATURE_SETS.get(tuple(doc.get("feature_names", FEATURE_NAMES)))
    features = known[0] if known else None
    if (features is None or doc["log_features"] != list(features.log) or not inputs
            or any(n not in features.names for n in inputs)):
        raise ValueError(f"{js}: trained on inputs {list(inputs)} (log of {doc['log_features']}); "
                         f"this code computes {list(FEATURE_NAMES)} (log of {list(LOG_FEATURES)}) "
                         f"or {list(PRIOR_FEATURE_NAMES)} (log of {list(PRIOR_LOG_FEATURES)})")
    data = npz.read_bytes()
    if hashlib.sha256(data).hexdigest() != doc["weights_sha256"]:
        raise ValueError(f"{npz}: checksum differs from {js.name}'s weights_sha256")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arch = Architecture.from_dict(doc["architecture"])
    given = tuple(doc.get("given", ()))
    targets = tuple(doc.get("targets", TARGET_NAMES))
    net = build_mlp(len(inputs) + len(given), len(targets), arch.hidden)
    linears = [m for m in net if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for i, lin in enumerate(linears):
            w, b = arrays[f"layer{i}.weight"], arrays[f"layer{i}.bias"]
            if tuple(w.shape) != tuple(lin.weight.shape):
                raise ValueError(f"{npz}: layer{i}.weight has shape {w.shape}, expected "
                                 f"{tuple(lin.weight.shape)}")
            lin.weight.copy_(torch.as_tensor(w, dtype=DTYPE))
            lin.bias.copy_(torch.as_tensor(b, dtype=DTYPE))
    net.eval()
    model = TrainedNetwork(
        architecture=arch, config=TrainConfig(**doc["train_config"]),
        x_scaler=Scaler(arrays["x_mean"], arrays["x_std"]),
        y_scaler=Scaler(arrays["y_mean"], arrays["y_std"]), net=net,
        inputs=inputs, given=given, targets=targets, train_loss=float(doc["train_loss"]),
        train_time=float(doc.get("train_time_s", 0.0)), info=doc.get("info", {}),
        features=features, log_targets=bool(doc.get("log_targets", False)),
    )
    model.info = {**model.info, "model_path": str(stem)}
    return model
