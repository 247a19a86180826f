"""The regression network of Algorithm 3: a small sigmoid MLP in torch, trained with Adam.

- Inputs: the features of :data:`~estimators.ml.features.FEATURE_NAMES` named in ``inputs``
  (default all seven; :data:`PEAKS_ONLY_INPUTS` leaves out the mean torque); the two gains
  enter as their natural logarithm (:data:`LOG_FEATURES`; torque amplitudes vary over more
  than a decade), then every input is standardised (mean and standard deviation of the
  training set; a constant input, e.g. the bit depth of a fixed-depth dataset, gets std 1).
- Given inputs (``given``, default none): further columns after the features, taken as they
  are (no logarithm) and standardised too: the hybrid estimator's network takes mu_k as one
  (trained for mu_s with mu_k known, docs/hybrid.md).
- Outputs: ``targets`` (default (mu_s, mu_k)), standardised the same way; the loss is the mean squared error of the
  standardised outputs (both targets weigh the same).
- Layers: ``Linear -> Sigmoid`` per hidden layer, then a linear output layer; float64.
- Training: full-batch Adam with a constant learning rate and L2 weight decay (torch's Adam
  ``weight_decay``), a fixed number of steps, initial weights from ``torch.manual_seed(seed)``
  (in a forked RNG state, so the caller's RNG is untouched), one CPU thread: the result is
  reproducible bit for bit on a given CPU and torch version.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any, Sequence

import numpy as np
import torch

from .features import FEATURE_NAMES

#: Features that enter the network as log(value) (they must be > 0).
LOG_FEATURES = ("gain_1", "gain_2")
TARGET_NAMES = ("mu_s", "mu_k")
#: Default network inputs: every feature.
DEFAULT_INPUTS: tuple[str, ...] = tuple(FEATURE_NAMES)
#: The issue's literal feature set (mean removed): two peaks, bit depth, mean inclination.
PEAKS_ONLY_INPUTS: tuple[str, ...] = tuple(n for n in FEATURE_NAMES if n != "mean_tau_m")
DTYPE = torch.float64


@dataclass(frozen=True)
class Architecture:
    """Hidden layer sizes and L2 weight decay: what cross-validation chooses.

    Attributes
    ----------
    hidden : tuple of int
        Units per hidden layer (depth = number of entries).
    weight_decay : float
        Adam's L2 weight decay [-].
    """

    hidden: tuple[int, ...]
    weight_decay: float = 0.0

    def label(self) -> str:
        return f"{'x'.join(map(str, self.hidden))} wd={self.weight_decay:g}"

    def to_dict(self) -> dict[str, Any]:
        return {"hidden": list(self.hidden), "weight_decay": self.weight_decay}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Architecture":
        return cls(tuple(int(h) for h in d["hidden"]), float(d["weight_decay"]))


@dataclass(frozen=True)
class TrainConfig:
    """Optimiser settings (not cross-validated).

    Attributes
    ----------
    lr : float
        Constant Adam learning rate.
    steps : int
        Full-batch Adam steps.
    seed : int
        Seed of the initial weights.
    threads : int
        torch CPU threads during training.
    """

    lr: float = 0.01
    steps: int = 2000
    seed: int = 0
    threads: int = 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class Scaler:
    """Affine standardisation z = (x - mean) / std, per column."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray) -> "Scaler":
        mean = x.mean(axis=0)
        std = x.std(axis=0)
        std = np.where(std > 1e-12 * np.maximum(1.0, np.abs(mean)), std, 1.0)
        return cls(mean, std)

    def transform(self, x: np.ndarray) -> np.ndarray:
        return (x - self.mean) / self.std

    def inverse(self, z: np.ndarray) -> np.ndarray:
        return z * self.std + self.mean


@dataclass(frozen=True)
class FeatureSet:
    """The columns of a feature row and which of them enter the network as their logarithm.

    Attributes
    ----------
    names : tuple of str
        Every feature of a row, in order (what the feature code computes).
    log : tuple of str
        Those taken as log(value) (they must be > 0).
    """

    names: tuple[str, ...] = FEATURE_NAMES
    log: tuple[str, ...] = LOG_FEATURES


#: The Well B networks' features (:mod:`estimators.ml.features`).
SPECTRAL_FEATURES = FeatureSet()


def input_transform(x: np.ndarray, inputs: Sequence[str] = DEFAULT_INPUTS,
                    given: Sequence[str] = (),
                    features: FeatureSet = SPECTRAL_FEATURES) -> np.ndarray:
    """Feature rows (all ``features.names``, then one column per ``given`` name) -> network
    inputs before standardisation: the ``inputs`` columns, with the log of ``features.log``,
    then the given columns as they are."""
    names = features.names
    width = len(names) + len(given)
    x = np.asarray(x, dtype=float)
    if x.size % width:
        raise ValueError(f"rows of {width} values expected ({len(names)} features"
                         f"{' and ' + ', '.join(given) if given else ''}), got shape {x.shape}")
    x = x.reshape(-1, width)
    cols = [names.index(n) for n in inputs] + list(range(len(names), width))
    x = x[:, cols].copy()
    for j, name in enumerate(inputs):
        if name in features.log:
            if np.any(x[:, j] <= 0):
                raise ValueError(f"feature {name} must be > 0 for its logarithm")
            x[:, j] = np.log(x[:, j])
    return x


def build_mlp(n_in: int, n_out: int, hidden: Sequence[int]) -> torch.nn.Sequential:
    """``Linear -> Sigmoid`` for each hidden size, then ``Linear`` to the outputs (float64)."""
    layers: list[torch.nn.Module] = []
    width = n_in
    for h in hidden:
        layers += [torch.nn.Linear(width, h, dtype=DTYPE), torch.nn.Sigmoid()]
        width = h
    layers.append(torch.nn.Linear(width, n_out, dtype=DTYPE))
    return torch.nn.Sequential(*layers)


@dataclass
class TrainedNetwork:
    """A trained network with its scalers: features (and any given values) in, targets out.

    Attributes
    ----------
    architecture : Architecture
    config : TrainConfig
    x_scaler, y_scaler : Scaler
        Standardisation of the (log-transformed) inputs and of the targets.
    net : torch.nn.Sequential
        The MLP (standardised in, standardised out).
    inputs : tuple of str
        The features the network takes, in order (a subset of FEATURE_NAMES).
    given : tuple of str
        Values the caller gives after the features (e.g. ``("mu_k",)``), in order.
    targets : tuple of str
        What it predicts, in order (default (mu_s, mu_k)).
    train_loss : float
        Final training loss (mean squared standardised error).
    features : FeatureSet
        The columns of a feature row (default the Well B networks' spectral features).
    log_targets : bool
        The network learns log(target) (errors relative to the value); ``predict`` returns
        the target.
    train_time : float
        Wall time of the fit [s].
    info : dict
        Free-form provenance (dataset, CV table ...), saved with the model.
    """

    architecture: Architecture
    config: TrainConfig
    x_scaler: Scaler
    y_scaler: Scaler
    net: torch.nn.Sequential
    inputs: tuple[str, ...] = DEFAULT_INPUTS
    given: tuple[str, ...] = ()
    targets: tuple[str, ...] = TARGET_NAMES
    train_loss: float = float("nan")
    train_time: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
    features: FeatureSet = SPECTRAL_FEATURES
    log_targets: bool = False

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The targets per row of ``x`` (all ``features.names``, then the ``given`` values;
        shape (n, n_features + len(given)) or one row) -> shape (n, len(targets))."""
        z = self.x_scaler.transform(input_transform(x, self.inputs, self.given, self.features))
        with torch.no_grad():
            out = self.y_scaler.inverse(self.net(torch.as_tensor(z, dtype=DTYPE)).numpy())
        return np.exp(out) if self.log_targets else out


def fit(x: np.ndarray, y: np.ndarray, architecture: Architecture,
        config: TrainConfig = TrainConfig(),
        inputs: Sequence[str] = DEFAULT_INPUTS, given: Sequence[str] = (),
        targets: Sequence[str] = TARGET_NAMES, features: FeatureSet = SPECTRAL_FEATURES,
        log_targets: bool = False, x_scaler: Scaler | None = None) -> TrainedNetwork:
    """Train a network on rows ``x`` (n, n_features + len(given): all ``features.names``, then
    the given values) and targets ``y`` (n, len(targets)), using the ``inputs`` features (see
    the module docstring); with ``log_targets`` it learns log(y) (targets > 0). ``x_scaler``
    standardises the inputs instead of one fitted to these rows (networks fitted on parts of a
    table share it, so that :func:`merge` can join them)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float).reshape(-1, len(targets))
    if x.shape[0] != y.shape[0] or x.shape[0] < 2:
        raise ValueError(f"need matching rows of x {x.shape} and y {y.shape} (at least 2)")
    t0 = time.perf_counter()
    inputs = tuple(inputs)
    unknown = [n for n in inputs if n not in features.names]
    if unknown or not inputs:
        raise ValueError(f"inputs {unknown or inputs} are not features {features.names}")
    if log_targets and np.any(y <= 0):
        raise ValueError("log targets must be > 0")
    xin = input_transform(x, inputs, given, features)
    yin = np.log(y) if log_targets else y
    xs, ys = x_scaler if x_scaler is not None else Scaler.fit(xin), Scaler.fit(yin)
    xt = torch.as_tensor(xs.transform(xin), dtype=DTYPE)
    yt = torch.as_tensor(ys.transform(yin), dtype=DTYPE)
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            net = build_mlp(len(inputs) + len(given), y.shape[1], architecture.hidden)
        opt = torch.optim.Adam(net.parameters(), lr=config.lr,
                               weight_decay=architecture.weight_decay)
        loss_fn = torch.nn.MSELoss()
        loss = torch.tensor(float("nan"))
        for _ in range(config.steps):
            opt.zero_grad()
            loss = loss_fn(net(xt), yt)
            loss.backward()
            opt.step()
        with torch.no_grad():
            final = float(loss_fn(net(xt), yt))
    finally:
        torch.set_num_threads(threads)
    net.eval()
    return TrainedNetwork(architecture, config, xs, ys, net, inputs, tuple(given),
                          tuple(targets), final, time.perf_counter() - t0, features=features,
                          log_targets=log_targets)


@dataclass(frozen=True)
class Metrics:
    """Regression metrics per target (default mu_s, mu_k).

    Attributes
    ----------
    n : int
        Number of points.
    r2 : tuple of float
        Coefficient of determination 1 - SS_res/SS_tot per target [-] (nan for n < 2).
    mae : tuple of float
        Mean absolute error per target [-].
    rmse : tuple of float
        Root mean squared error per target [-].
    targets : tuple of str
        The targets, in the order of the tuples.
    """

    n: int
    r2: tuple[float, ...]
    mae: tuple[float, ...]
    rmse: tuple[float, ...]
    targets: tuple[str, ...] = TARGET_NAMES

    def of(self, target: str) -> tuple[float, float]:
        """(R^2, MAE) of ``target``; nan, nan if it is not one of the targets."""
        if target not in self.targets:
            return float("nan"), float("nan")
        j = self.targets.index(target)
        return self.r2[j], self.mae[j]

    def to_dict(self) -> dict[str, Any]:
        return {"n": self.n, **{f"r2_{t}": self.r2[i] for i, t in enumerate(self.targets)},
                **{f"mae_{t}": self.mae[i] for i, t in enumerate(self.targets)},
                **{f"rmse_{t}": self.rmse[i] for i, t in enumerate(self.targets)}}


def metrics(y_true: np.ndarray, y_pred: np.ndarray,
            targets: Sequence[str] = TARGET_NAMES) -> Metrics:
    """R^2, MAE and RMSE per target column."""
    k = len(targets)
    yt = np.asarray(y_true, dtype=float).reshape(-1, k)
    yp = np.asarray(y_pred, dtype=float).reshape(-1, k)
    n = yt.shape[0]
    err = yp - yt
    if n == 0:
        nans = (float("nan"),) * k
        return Metrics(0, nans, nans, nans, tuple(targets))
    ss_res = np.sum(err**2, axis=0)
    ss_tot = np.sum((yt - yt.mean(axis=0)) ** 2, axis=0)
    r2 = np.where(ss_tot > 0, 1.0 - ss_res / np.where(ss_tot > 0, ss_tot, 1.0), np.nan) if n > 1 \
        else np.full(k, np.nan)
    mae = np.mean(np.abs(err), axis=0)
    rmse = np.sqrt(np.mean(err**2, axis=0))
    return Metrics(n, tuple(map(float, r2)), tuple(map(float, mae)), tuple(map(float, rmse)),
                   tuple(targets))


def merge(members: Sequence[TrainedNetwork], targets: Sequence[str]) -> TrainedNetwork:
    """One network whose outputs are the mean of its members' outputs per target: a member
    predicts one or more of ``targets``; the members' layers are stacked side by side
    (block-diagonal) and each member's output scaling is folded into the last layer, so the
    result is a plain MLP of the summed widths that predicts exactly the mean of the members
    that predict each target (the geometric mean with log targets).

    Every member must share the inputs, the input scaler, the feature set, the target
    transform and the depth of the hidden layers.
    """
    first = members[0]
    for m in members[1:]:
        if (m.inputs != first.inputs or m.given != first.given or m.features != first.features
                or m.log_targets != first.log_targets
                or len(m.architecture.hidden) != len(first.architecture.hidden)
                or not np.array_equal(m.x_scaler.mean, first.x_scaler.mean)
                or not np.array_equal(m.x_scaler.std, first.x_scaler.std)):
            raise ValueError("merge: the members differ in inputs, scaling or depth")
    targets = tuple(targets)
    linears = [[lin for lin in m.net if isinstance(lin, torch.nn.Linear)] for m in members]
    hidden = tuple(sum(m.architecture.hidden[k] for m in members)
                   for k in range(len(first.architecture.hidden)))
    net = build_mlp(len(first.inputs) + len(first.given), len(targets), hidden)
    out_lin = [lin for lin in net if isinstance(lin, torch.nn.Linear)]
    count = np.zeros(len(targets))
    for m in members:
        for t in m.targets:
            count[targets.index(t)] += 1
    if np.any(count == 0):
        raise ValueError(f"merge: no member predicts "
                         f"{[t for t, c in zip(targets, count) if not c]}")
    with torch.no_grad():
        out_lin[0].weight.copy_(torch.cat([ls[0].weight for ls in linears], dim=0))
        out_lin[0].bias.copy_(torch.cat([ls[0].bias for ls in linears]))
        for k in range(1, len(hidden)):
            out_lin[k].weight.copy_(torch.block_diag(*[ls[k].weight for ls in linears]))
            out_lin[k].bias.copy_(torch.cat([ls[k].bias for ls in linears]))
        w_out = torch.zeros_like(out_lin[-1].weight)
        b_out = torch.zeros_like(out_lin[-1].bias)
        col = 0
        for m, ls in zip(members, linears):
            width = m.architecture.hidden[-1]
            for r, t in enumerate(m.targets):
                j = targets.index(t)
                mean, std = float(m.y_scaler.mean[r]), float(m.y_scaler.std[r])
                w_out[j, col:col + width] += std * ls[-1].weight[r] / count[j]
                b_out[j] += (std * ls[-1].bias[r] + mean) / count[j]
            col += width
        out_lin[-1].weight.copy_(w_out)
        out_lin[-1].bias.copy_(b_out)
    net.eval()
    arch = Architecture(hidden, first.architecture.weight_decay)
    return TrainedNetwork(arch, first.config, first.x_scaler,
                          Scaler(np.zeros(len(targets)), np.ones(len(targets))), net,
                          first.inputs, first.given, targets,
                          float(np.mean([m.train_loss for m in members])),
                          float(sum(m.train_time for m in members)),
                          features=first.features, log_targets=first.log_targets)
