"""The comparison's report: Tables II/III beside the paper's (Markdown) and its figures (PNG).

:func:`summary_table` is the one-table view (printed by the CLI, quoted in the README);
:func:`write_report` writes ``DIR/report.md`` and ``DIR/figures/``:

- ``timeseries_case-<c>.png``: the noise-free short record of each case (stick-slip);
- ``observer_convergence.png``: mu_s_hat and mu_k_hat against time for every run;
- ``rdf_omega_c_search_case-<c>.png``: the RDF's omega_c search (S curve) on the first run;
- ``estimates_scatter.png``: every run's (mu_k, mu_s) estimates by the ML estimator and the
  observer (the RDF's mu_k on the axis), the truth and the paper's mean +- std.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from estimators.methods import METHODS, row_source

from .cases import METHOD_NAMES, PARAMETERS, TABLE_ROWS, case as get_case

Doc = dict[str, Any]
TABLE_TITLES = {"1": "Table II", "2": "Table III"}


def _ms(mean: float | None, std: float | None, digits: int = 4) -> str:
    if mean is None:
        return "-"
    return f"{mean:.{digits}f}" + (f" ({std:.{digits}f})" if std is not None else "")


def _paper_ms(cell: dict[str, Any] | None) -> str:
    if cell is None or cell.get("paper_mean") is None:
        return "-"
    return f"{cell['paper_mean']:g} ({cell['paper_std']:g})"


def _cell(doc: Doc, c: str, m: str, p: str) -> dict[str, Any] | None:
    return doc["cases"][c]["methods"].get(m, {}).get("params", {}).get(p)


def _verdict(cell: dict[str, Any] | None) -> str:
    if cell is None or cell.get("better_bias") is None:
        return "-"
    b = "yes" if cell["better_bias"] else "**no**"
    s = "yes" if cell.get("better_std") else ("-" if cell.get("better_std") is None else "**no**")
    return f"{b} / {s}"


def _value(doc: Doc, c: str, m: str, p: str) -> str:
    cell = _cell(doc, c, m, p)
    if cell is None:
        return "N.A."
    if cell["mean"] is None and cell.get("n_unidentified"):
        return "not identified"
    return _ms(cell["mean"], cell["std"])


def _interval(cell: dict[str, Any] | None, digits: int = 3) -> str:
    """The mean 90% interval of a cell and how many runs' intervals hold the truth."""
    if cell is None or cell.get("mean_interval") is None:
        return "-"
    lo, hi = cell["mean_interval"]
    n_cov = int(round(cell["coverage"] * cell["n"]))
    extra = f"; {cell['n_unidentified']} n.i." if cell.get("n_unidentified") else ""
    return f"[{lo:.{digits}f}, {hi:.{digits}f}], {n_cov}/{cell['n']}{extra}"


def summary_table(doc: Doc) -> str:
    """All cases in one Markdown table: here mean (std) beside the paper's, the mean 90%
    interval and its coverage (runs whose interval holds the truth), and whether each cell
    beats the paper in bias and in spread."""
    L = ["| case | algorithm | mu_s here | mu_s 90% interval, coverage | mu_s paper | mu_k here | "
         "mu_k 90% interval, coverage | mu_k paper | better than paper, mu_s (bias / std) | "
         "mu_k (bias / std) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for c, cs in doc["cases"].items():
        label = get_case(c).label()
        for m in (x for x in TABLE_ROWS if x in cs["methods"]):
            n = cs["methods"][m]["n_ok"]
            L.append(
                f"| {label} | {METHOD_NAMES[m]} (n={n}) | {_value(doc, c, m, 'mu_s')} | "
                f"{_interval(_cell(doc, c, m, 'mu_s'))} | "
                f"{_paper_ms(_cell(doc, c, m, 'mu_s')) if m != 'rdf' else 'N.A.'} | "
                f"{_value(doc, c, m, 'mu_k')} | {_interval(_cell(doc, c, m, 'mu_k'))} | "
                f"{_paper_ms(_cell(doc, c, m, 'mu_k'))} | "
                f"{_verdict(_cell(doc, c, m, 'mu_s'))} | {_verdict(_cell(doc, c, m, 'mu_k'))} |")
    return "\n".join(L)


def _case_tables(doc: Doc, c: str) -> list[str]:
    cs = doc["cases"][c]
    case = get_case(c)
    title = TABLE_TITLES.get(c, "No table in the paper")
    L = [f"## Case {case.label()}: {title}", "",
         f"True mu_s {case.mu_s:g}, mu_k {case.mu_k:g} ({case.source}); "
         f"{cs['n_done']} of {cs['n_runs']} runs done, {cs['n_failed_runs']} failed runs.", "",
         "| algorithm | mu_s here | mu_s paper | mu_k here | mu_k paper |",
         "|---|---|---|---|---|"]
    methods = [m for m in TABLE_ROWS if m in cs["methods"]]
    for m in methods:
        L.append(f"| {METHOD_NAMES[m]} | {_value(doc, c, m, 'mu_s')} | "
                 f"{_paper_ms(_cell(doc, c, m, 'mu_s')) if m != 'rdf' else 'N.A.'} | "
                 f"{_value(doc, c, m, 'mu_k')} | {_paper_ms(_cell(doc, c, m, 'mu_k'))} |")
    L += ["", "| algorithm | parameter | n | bias here | bias paper | std here | std paper | "
          "RMSE here | min .. max | better: bias / std | 90% interval coverage | mean width |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    unidentified = []
    for m in methods:
        for p in PARAMETERS + ("omega_c",):
            cell = _cell(doc, c, m, p)
            if cell is not None and cell.get("n_unidentified"):
                unidentified.append(f"- {METHOD_NAMES[m]}, {p}: not identified in "
                                    f"{cell['n_unidentified']} runs: "
                                    + " / ".join(cell.get("reasons", [])))
            if cell is None or cell["mean"] is None:
                continue
            pb = "-" if cell["paper_bias"] is None else f"{cell['paper_bias']:+.4f}"
            ps = "-" if cell["paper_std"] is None else f"{cell['paper_std']:g}"
            std = "-" if cell["std"] is None else f"{cell['std']:.4f}"
            cov = "-" if cell.get("coverage") is None else f"{100 * cell['coverage']:.0f}%"
            width = "-" if cell.get("mean_width") is None else f"{cell['mean_width']:.4f}"
            L.append(f"| {METHOD_NAMES[m]} | {p} | {cell['n']} | {cell['bias']:+.4f} | {pb} | "
                     f"{std} | {ps} | {cell['rmse']:.4f} | {cell['min']:.4f} .. "
                     f"{cell['max']:.4f} | {_verdict(cell)} | {cov} | {width} |")
    if unidentified:
        L += [""] + unidentified
    L += ["", "| algorithm | estimates | failed | runtime per estimate: mean / median / max [s] |",
          "|---|---|---|---|"]
    for m in methods:
        ms = cs["methods"][m]
        rt = "-" if ms["runtime_mean"] is None else (
            f"{ms['runtime_mean']:.3f} / {ms['runtime_median']:.3f} / {ms['runtime_max']:.3f}")
        extra = ""
        if ms.get("omega_c_identified") is not None:
            extra = f" (omega_c identified in {ms['omega_c_identified']} of {ms['n_ok']})"
        L.append(f"| {METHOD_NAMES[m]}{extra} | {ms['n_ok']} | {ms['n_failed']} | {rt} |")
    errors = [(m, e) for m in methods for e in cs["methods"][m]["errors"]]
    if errors or cs["failed_runs"]:
        L += ["", "Failures:", ""]
        L += [f"- run seed {f['seed']}: simulation failed: {f['error']}" for f in cs["failed_runs"]]
        L += [f"- {METHOD_NAMES[m]}, seed {e['seed']}: {e['error_type']}: {e['error']}"
              for m, e in errors[:20]]
        if len(errors) > 20:
            L.append(f"- ... {len(errors) - 20} more in compare.json")
    return L + [""]


def render_report(doc: Doc, figures: Sequence[Path] = (), out: Path | None = None) -> str:
    """The report as Markdown (figures linked relative to ``out``)."""
    cfg = doc["config"]
    snr = cfg["snr_db"]
    L = ["# Tables II and III: the three estimators against the paper", "",
         f"Made {doc['created']}" + (f" by `{doc['command']}`" if doc.get("command") else "")
         + f"; {doc['workers'] or 'no'} dask workers, wall time {doc['wall_s']:.0f} s for the "
         f"runs made now (load average at start {doc['machine']['load_avg_start']}, at the end "
         f"{doc['machine']['load_avg_end']}, {doc['machine']['cpus']} CPUs).", "",
         "## What each run is", "",
         f"For each case and noise seed s in {cfg['first_seed']}..{cfg['first_seed'] + cfg['runs'] - 1}:", "",
         f"1. The plant (`DrillString.fmu`, Well B, bit at 2500 m, omega_c 14 rpm, 60 rpm set-point) "
         f"is simulated from rest for {cfg['observer_duration']:g} s at {cfg['sample_rate']:g} Hz, "
         "noise-free (once per case: the plant is deterministic and the noise does not feed "
         "back into it; only the noise differs between the runs of a case).",
         f"2. **Long record** ({cfg['observer_duration']:g} s): white Gaussian noise at "
         f"{snr:g} dB SNR with seed s on tau_m, omega_td and tau_surface, the signal power "
         "measured over the record. The **adaptive observer** estimates from its tau_m and "
         "omega_td (it needs long records; its estimate is the mean over the second half).",
         f"3. **Short record** (the first {cfg['short_duration']:g} s of the noise-free record, "
         f"identical to a {cfg['short_duration']:g} s simulation from rest): noise at {snr:g} dB "
         "with the same seed s, the power measured over these seconds; the noise is the same "
         "standard-normal draw as in the first part of the long record, scaled to this record's "
         "power. The **RDF** estimates from tau_surface and omega_td (Algorithm 2's inputs), the "
         f"**ML estimator** from tau_m (network `{Path(cfg['ml_model']).name}`, trained at the "
         "case depth on 120 s records). The RDF also searches omega_c (Algorithm 2's "
         "dichotomy); on these 60 rpm stick-slip records omega_c is not identifiable "
         "(docs/design.md section 5, fact (d)) and is counted as identified or not; the record "
         "designed for it (`estimators.rdf.omega_c_excitation`) is not part of this job, as "
         "the paper's tables hold no omega_c.", "",
         "Each method thus sees the data of its own 75-run study (benchmarks/observer_accuracy.py, "
         "benchmarks/rdf_speed.py --accuracy, the ML study's case runs). mean (std): sample mean "
         "and standard deviation (ddof 1) over the runs; bias = mean - true; RMSE over the runs. "
         "Every estimate carries a 90% interval made from its estimator's own information "
         "(docs/observer.md, docs/rdf.md, docs/ml.md); the tables give the mean interval, how "
         "many runs' intervals hold the true value (coverage) and their mean width. A cell's "
         "runs share the plant and differ only in the noise, so its coverage is not the "
         "estimator's coverage over a prior (`benchmarks/coverage.py`): a bias that is "
         "systematic at this point is within the interval or not for nearly every run alike. "
         "The paper's bias is its mean minus the same true value. \"better\": |bias| and std "
         "below the paper's. Runtime per estimate: the estimator's own timing on a worker.", ""]
    for m in METHODS:
        if m.name in cfg["methods"] and m.about:
            L += [m.about.format(**cfg), ""]
    snrs = {c: cs["snr_db_empirical"] for c, cs in doc["cases"].items()}
    parts = []
    for c, s in snrs.items():
        if s.get("short"):
            parts.append(f"case {c}: long " + ", ".join(f"{k} {v:.2f}" for k, v in s["long"].items())
                         + "; short " + ", ".join(f"{k} {v:.2f}" for k, v in s["short"].items()))
    if parts:
        L += ["Measured SNR [dB], mean over the runs: " + "; ".join(parts) + ".", ""]
    L += ["## Summary", "", summary_table(doc), ""]
    for c in doc["cases"]:
        L += _case_tables(doc, c)
    if "1-text" in doc["cases"]:
        L += ["Case 1-text: the paper's text names mu_s 0.42 and mu_k 0.29 for the first case, "
              "its Table II caption 0.34 and 0.187; the table's means (0.358/0.192, 0.332/0.19, "
              "0.1892) are those of the caption's case, so Table II is compared with case 1 "
              "and 1-text is reported without paper numbers.", ""]
    if figures:
        L += ["## Figures", ""]
        for f in figures:
            rel = f.relative_to(out) if out is not None else f
            L += [f"![{f.stem}]({rel})", ""]
    return "\n".join(L) + "\n"


# ---- figures -----------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def timeseries_figure(case_name: str, duration: float, sample_rate: float, path: Path) -> Path:
    """The noise-free short record of a case: top-drive and bit speed, motor and surface torque."""
    from harness.plots import plot_time_series
    from harness.simulation import simulate_with_truth

    c = get_case(case_name)
    rec, truth = simulate_with_truth(c.start_values, duration, sample_rate)
    return plot_time_series(rec.time, rec.omega_td, truth.omega_bit, rec.tau_m, path,
                            title=f"Case {c.label()}: {duration:g} s from rest, noise-free "
                                  "(stick-slip)", tau_surface=rec.tau_surface)


def observer_convergence_figure(doc: Doc, run_docs: dict[str, list[Doc]], path: Path) -> Path | None:
    """mu_s_hat and mu_k_hat against time, every run of every case (one row per case)."""
    from harness.plots import save_figure

    cases = [c for c in doc["cases"] if any(d["estimates"].get("observer", {}).get("ok")
                                             for d in run_docs.get(c, []))]
    if not cases:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 3.2 * len(cases)), squeeze=False)
    for i, c in enumerate(cases):
        case = get_case(c)
        ests = [d["estimates"]["observer"] for d in run_docs[c]
                if d["estimates"].get("observer", {}).get("ok")]
        for j, p in enumerate(PARAMETERS):
            ax = axes[i, j]
            for e in ests:
                h = e["diagnostics"]["history"]
                ax.plot(h["time"], h[f"{p}_hat"], lw=0.6, alpha=0.35, color="C0")
            h0 = ests[0]["diagnostics"]["history"]
            ax.axhline(case.true[p], color="k", ls="--", lw=1.2, label="true value")
            cell = _cell(doc, c, "observer", p)
            if cell is not None and cell.get("paper_mean") is not None:
                ax.axhspan(cell["paper_mean"] - cell["paper_std"], cell["paper_mean"] + cell["paper_std"],
                           color="C3", alpha=0.12, label="paper mean +- std")
            mean = ""
            if cell is not None and cell["mean"] is not None:
                ax.axhline(cell["mean"], color="C0", lw=1.6,
                           label="mean of the runs' estimates (window means)")
                mean = f"; estimates' mean {cell['mean']:.4f}"
            w0 = ests[0]["diagnostics"].get("window_start")
            if w0 is not None:
                ax.axvspan(w0, h0["time"][-1], color="0.88", zorder=0,
                           label="averaging window (Algorithm 1's limit)")
            ax.set_title(f"case {case.label()}: {p}_hat, {len(ests)} runs{mean}", fontsize=9)
            ax.set_xlabel("time [s]")
            ax.set_ylabel(p)
            ax.grid(alpha=0.3)
    rect = _shared_legend(fig, axes)
    fig.suptitle("Adaptive observer: the estimates against time on the long records "
                 "(thin lines: one per run)")
    return save_figure(fig, path, rect=rect)


def _shared_legend(fig: Any, axes: Any, ncol: int = 4) -> tuple[float, float, float, float]:
    """One legend below the axes with every distinct label of any axis (so none hides data);
    returns the layout rectangle that leaves room for it."""
    seen: dict[str, Any] = {}
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    fig.legend(list(seen.values()), list(seen), loc="lower center", ncol=ncol, fontsize=8,
               frameon=False)
    rows = -(-len(seen) // ncol)
    height = fig.get_size_inches()[1]
    return (0.0, min(0.4, 0.25 * rows / height + 0.01), 1.0, 1.0)


def rdf_search_figure(doc: Doc, case_name: str, path: Path,
                      run_docs: Sequence[Doc] = (),
                      say: Callable[[str], None] | None = None) -> Path | None:
    """The RDF's omega_c search (S curve) on the first run of a case, re-estimated here: the
    run's short noisy record is rebuilt from the case and the seed (a short simulation from
    rest is the head of the long one, bit for bit), and the estimate is checked against the
    stored one of that run. None (and a message) when the RDF refuses that record: the
    run's document holds the reason."""
    from estimators import EstimationError
    from estimators.rdf import estimate
    from estimators.rdf.plot import plot_s_curve

    from harness.noise import add_noise
    from harness.simulation import simulate

    cfg = doc["config"]
    c = get_case(case_name)
    seed = cfg["first_seed"]
    rec = add_noise(simulate(c.start_values, cfg["short_duration"], cfg["sample_rate"]),
                    cfg["snr_db"], seed)
    try:
        est = estimate(rec)
    except EstimationError as exc:
        if say is not None:
            say(f"no RDF figure for case {case_name}: the RDF refuses seed {seed}'s record ({exc})")
        return None
    stored = [d["estimates"]["rdf"] for d in run_docs
              if d["seed"] == seed and d["estimates"].get("rdf", {}).get("ok")]
    if stored and stored[0]["mu_k"] != est.mu_k and say is not None:
        say(f"warning: case {case_name} seed {seed}: the RDF re-estimate for the figure gives "
            f"mu_k {est.mu_k!r}, the run stored {stored[0]['mu_k']!r}")
    return plot_s_curve(est, path, title=f"RDF omega_c search, case {c.label()}, "
                        f"{cfg['snr_db']:g} dB seed {seed}: mu_k {est.mu_k:.4f}",
                        omega_c_true=rec.parameter("omega_c"), mu_k_true=c.mu_k)


def scatter_figure(doc: Doc, run_docs: dict[str, list[Doc]], path: Path) -> Path | None:
    """Per case: each run's (mu_k, mu_s) by the ML estimator and the observer, the RDF's mu_k
    as ticks on the axis, the truth, and the paper's mean +- std of each method."""
    from harness.plots import save_figure

    cases = list(doc["cases"])
    if not cases:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.8), squeeze=False)
    colors = {"observer": "C0", "rdf": "C2", "ml": "C1", "hybrid": "C3"}
    for ax, c in zip(axes[0], cases):
        case = get_case(c)
        ys: list[float] = [case.mu_s]
        for m in ("ml", "observer", "hybrid"):
            pts = np.array([(d["estimates"][m]["mu_k"], d["estimates"][m]["mu_s"])
                            for d in run_docs.get(c, []) if d["estimates"].get(m, {}).get("ok")])
            if pts.size:
                ax.scatter(pts[:, 0], pts[:, 1], s=14, alpha=0.6, color=colors[m],
                           label=f"{METHOD_NAMES[m]}: one point per run")
                ys += list(pts[:, 1])
            sc, kc = _cell(doc, c, m, "mu_s"), _cell(doc, c, m, "mu_k")
            if sc and kc and sc.get("paper_mean") is not None:
                ax.errorbar(kc["paper_mean"], sc["paper_mean"], xerr=kc["paper_std"],
                            yerr=sc["paper_std"], fmt="s", mfc="none", color=colors[m], capsize=3,
                            label=f"paper, {METHOD_NAMES[m]}: mean +- std")
                ys += [sc["paper_mean"] - sc["paper_std"], sc["paper_mean"] + sc["paper_std"]]
        rdf = [d["estimates"]["rdf"]["mu_k"] for d in run_docs.get(c, [])
               if d["estimates"].get("rdf", {}).get("ok")]
        lo = min(ys) - 0.01
        if rdf:
            ax.plot(rdf, np.full(len(rdf), lo + 0.002), "|", color=colors["rdf"], ms=10,
                    label="recursive dynamics: mu_k of each run (no mu_s)")
        kc = _cell(doc, c, "rdf", "mu_k")
        if kc and kc.get("paper_mean") is not None:
            ax.errorbar(kc["paper_mean"], lo + 0.006, xerr=kc["paper_std"], fmt="s", mfc="none",
                        color=colors["rdf"], capsize=3, label="paper, RDF mu_k: mean +- std")
        ax.plot(case.mu_k, case.mu_s, "k*", ms=14, label="truth")
        ax.set_ylim(lo, max(ys) + 0.01)
        ax.set_xlabel("mu_k estimate")
        ax.set_ylabel("mu_s estimate")
        n = len(run_docs.get(c, []))
        ax.set_title(f"case {case.label()}, {n} runs", fontsize=10)
        ax.grid(alpha=0.3)
    rect = _shared_legend(fig, axes, ncol=3)
    fig.suptitle("Estimates of every run: ML and observer (mu_k, mu_s), RDF (mu_k)")
    return save_figure(fig, path, rect=rect)


def _values(run_docs: Sequence[Doc], row: str, p: str) -> list[float]:
    """Every run's estimate of ``p`` by a table row (a method or a hybrid candidate)."""
    owner = row_source(row)
    if owner is None:
        return [d["estimates"][row][p] for d in run_docs
                if d["estimates"].get(row, {}).get("ok") and d["estimates"][row][p] is not None]
    m, source = owner
    return [x["value"] for d in run_docs if d["estimates"].get(m, {}).get("ok")
            for x in d["estimates"][m]["diagnostics"].get("candidates", [])
            if x["source"] == source and x["value"] is not None and p == "mu_s"]


def methods_figure(doc: Doc, run_docs: dict[str, list[Doc]], path: Path) -> Path | None:
    """Per case, mu_s and mu_k of every run by every row of the tables side by side (the
    industry baseline's mu_k among them), the truth as a line: what each method adds over the
    baseline."""
    from harness.plots import save_figure

    cases = list(doc["cases"])
    if not cases:
        return None
    plt = _plt()
    fig, axes = plt.subplots(2, len(cases), figsize=(4.6 * len(cases), 7.5), squeeze=False)
    rng = np.random.default_rng(0)
    for j, c in enumerate(cases):
        case = get_case(c)
        rows = [m for m in TABLE_ROWS if m in doc["cases"][c]["methods"]]
        for i, p in enumerate(PARAMETERS):
            ax = axes[i][j]
            for k, m in enumerate(rows):
                v = np.asarray(_values(run_docs.get(c, []), m, p))
                if v.size:
                    ax.scatter(k + 0.12 * rng.standard_normal(v.size), v, s=8, alpha=0.5,
                               color=f"C{k}")
                    ax.errorbar(k, v.mean(), yerr=v.std(ddof=1) if v.size > 1 else 0.0,
                                fmt="_", color="k", ms=14, capsize=4)
            ax.axhline(case.true[p], color="k", ls="--", lw=1, label="truth")
            ax.set_xticks(range(len(rows)))
            ax.set_xticklabels([METHOD_NAMES[m] for m in rows], rotation=40, ha="right",
                               fontsize=7)
            ax.set_ylabel(p)
            ax.set_title(f"case {case.label()}: {p}", fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Every run's estimate by each method (black: mean +- std)\nthe industry "
                 "baseline gives one factor, shown as mu_k", fontsize=9)
    return save_figure(fig, path)


def _observer_figures(doc: Doc, run_docs: dict[str, list[Doc]], figdir: Path,
                      say: Callable[[str], None]) -> list[Path]:
    p = observer_convergence_figure(doc, run_docs, figdir / "observer_convergence.png")
    return [] if p is None else [p]


def _rdf_figures(doc: Doc, run_docs: dict[str, list[Doc]], figdir: Path,
                 say: Callable[[str], None]) -> list[Path]:
    figs = []
    for c in doc["cases"]:
        p = rdf_search_figure(doc, c, figdir / f"rdf_omega_c_search_case-{c}.png",
                              run_docs.get(c, []), say)
        if p is not None:
            figs.append(p)
    return figs


#: The figures about one method's runs, drawn when the comparison ran it.
METHOD_FIGURES: dict[str, Callable[[Doc, dict[str, list[Doc]], Path, Callable[[str], None]],
                                   list[Path]]] = {"observer": _observer_figures,
                                                   "rdf": _rdf_figures}


def write_report(doc: Doc, run_docs: dict[str, list[Doc]], out: Path,
                 say: Callable[[str], None] | None = None) -> tuple[Path, list[Path]]:
    """Write ``out/figures/*.png`` and ``out/report.md``; returns (report, figures)."""
    say = say or (lambda s: None)
    cfg = doc["config"]
    figdir = out / "figures"
    figs: list[Path] = []
    for c in doc["cases"]:
        figs.append(timeseries_figure(c, cfg["short_duration"], cfg["sample_rate"],
                                      figdir / f"timeseries_case-{c}.png"))
    for m in METHODS:
        if m.name in cfg["methods"] and m.name in METHOD_FIGURES:
            figs += METHOD_FIGURES[m.name](doc, run_docs, figdir, say)
    p = scatter_figure(doc, run_docs, figdir / "estimates_scatter.png")
    if p is not None:
        figs.append(p)
    if any(not m.paper for m in METHODS if m.name in cfg["methods"]):
        # the paper's three have the scatter; the others need a figure of every method's runs
        p = methods_figure(doc, run_docs, figdir / "estimates_by_method.png")
        if p is not None:
            figs.append(p)
    path = out / "report.md"
    path.write_text(render_report(doc, figs, out))
    say(f"wrote {path} and {len(figs)} figures in {figdir}")
    return path, figs
