"""ML on a new well: a campaign on that well, a network trained on it, shipped into a folder.

``python -m harness ml-study --well WELL.toml --out DIR [--ship]`` (:func:`run_well_study`):

1. two datasets on the well of the well file (its string, survey, normal force, damping,
   omega_c, top drive and set-point; nothing of Well B): ``train`` (1000 points at scale 1:
   mu_s 0.2-0.83, mu_k/mu_s 0.2-0.65, the DS1 ranges) and ``test`` (125 points, TS's ranges,
   another seed), the bit depth drawn from ``DEPTH_SPAN`` around the file's bit depth (the bit
   moves while drilling), cut at the survey's end; 120 s records from rest at 100 Hz, 10 dB
   noise on tau_m and omega_td per point, as the paper's datasets;
2. a network chosen by k-fold cross-validation on ``train``, scored on ``test`` (R^2, MAE,
   scatter plot);
3. ``DIR/report.md``, ``DIR/metrics.json``, ``DIR/models/nn_well.{npz,json}`` and with ``ship``
   ``DIR/model.{npz,json}``: what ``estimate DATA --well WELL.toml --method ml --ml-model DIR``
   uses. The model records its training domain (:mod:`estimators.ml.domain`): it refuses
   records of another well.
"""

from __future__ import annotations

import re
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Callable

from harness.record import to_json
from harness.well_file import WellFile, WellFileError

from estimators.ml.estimator import SHIPPED_NAME
from .ml_datasets import PAPER_DATASETS, DatasetSpec, generate
from .ml_study import StudyConfig, _say, scatter_plot, ship, split_metrics, train_or_load

#: The bit depths of the training data: the file's bit depth times this span.
DEPTH_SPAN = (0.9, 1.1)
#: What the campaign takes from the well file: everything but the unknowns and the bit depth.
_SAMPLED = ("mu_s", "mu_k", "bitDepth")


def well_dataset_specs(well: WellFile, scale: float) -> dict[str, DatasetSpec]:
    """The ``train`` and ``test`` datasets of a well (module docstring)."""
    missing = [k for k in ("kp", "ki", "setpoint_time_constant") if getattr(well, k) is None]
    if missing:
        raise WellFileError(f"{well.path}: the ML training simulates the rig's PI speed "
                            f"controller; give top_drive.{', top_drive.'.join(missing)}")
    fixed = {k: v for k, v in well.simulation_start_values().items() if k not in _SAMPLED}
    end = float(well.well().survey.md[-1])
    depth = (DEPTH_SPAN[0] * well.bit_depth, min(DEPTH_SPAN[1] * well.bit_depth, end))
    slug = re.sub(r"[^A-Za-z0-9]+", "-", well.name).strip("-").lower() or "well"
    out = {}
    for key, paper, n, seed, noise in (("train", "ds1", 1000, 1, 500_000),
                                       ("test", "ts", 125, 3, 600_000)):
        p = PAPER_DATASETS[paper]
        out[key] = DatasetSpec(
            f"{slug}-{key}" + ("" if scale == 1.0 else f"-x{scale:g}"),
            max(20, int(round(n * scale))), p.mu_s, p.f_rat, depth, seed=seed, noise_seed0=noise,
            fixed=fixed, description=f"{key} set of {well.name} ({well.path.name}): "
                                     f"{p.description.split(':')[0]} ranges, depth "
                                     f"{depth[0]:.0f}-{depth[1]:.0f} m")
    return out


def run_well_study(cfg: StudyConfig, well: WellFile,
                   say: Callable[[str], None] = _say) -> dict[str, Any]:
    """Generate the well's datasets, train and score a network, ship it (module docstring)."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    specs = well_dataset_specs(well, cfg.scale)
    data = {}
    for key, spec in specs.items():
        say(f"dataset {spec.name}: {spec.n} points on {well.name}")
        data[key] = generate(spec, out / key, compute=cfg.compute)
        say(f"  {asdict(data[key].counts)}")
    model = train_or_load("nn_well", data["train"], replace(cfg, out=out))
    scores = split_metrics(model, data["test"])["all"]
    fig = scatter_plot(model, data["test"], f"network for {well.name} on its test set",
                       out / "test_scatter.png")
    doc = {"well": well.describe(), "datasets": {k: d.spec.to_dict() for k, d in data.items()},
           "counts": {k: asdict(d.counts) for k, d in data.items()},
           "architecture": model.architecture.to_dict(), "test_metrics": scores.to_dict(),
           "wall_s": time.perf_counter() - t0}
    (out / "metrics.json").write_text(to_json(doc, indent=2, allow_nan=True) + "\n")
    (out / "report.md").write_text(
        f"# ML network for {well.name}\n\nWell file: `{well.path}`. Datasets: "
        + ", ".join(f"{d.spec.name} ({d.counts.n_kept} of {d.spec.n} points kept)"
                    for d in data.values())
        + f".\n\nChosen: {model.architecture.label()}. On the test set ({scores.n} points): "
        f"R2 mu_s {scores.r2[0]:.3f}, mu_k {scores.r2[1]:.3f}; MAE mu_s {scores.mae[0]:.4f}, "
        f"mu_k {scores.mae[1]:.4f}.\n\n![test set]({fig.name})\n")
    if cfg.ship:
        stem = out / "models" / "nn_well"
        ship(stem, SHIPPED_NAME, out)
        say(f"shipped {stem} -> {out / SHIPPED_NAME}.{{npz,json}}: use it with --method ml "
            f"--ml-model {out}")
    say(f"wrote {out / 'report.md'}, {out / 'metrics.json'}, {fig.name}")
    return doc


__all__ = ["DEPTH_SPAN", "run_well_study", "well_dataset_specs"]
