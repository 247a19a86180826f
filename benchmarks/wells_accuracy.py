"""Accuracy of every estimator by well class on the cross-well test set (issue 29, item 4).

    .venv/bin/python benchmarks/wells_accuracy.py DIR [--png FILE]

DIR is the ``wells-test`` folder of a coverage run (``benchmarks/coverage.py --set wells-test
--out OUT`` writes ``OUT/wells-test-<digest>``); the draws done so far are read, so a run
still going (or stopped and to be resumed) gives its table too. Prints, per estimator and
parameter, over all draws and per well class (trajectory, depth, normal-force model; classes
with fewer than 30 returned values marked): the median and 90th percentile of |estimate -
true| / true of the returned values, the share withheld as not identified, the coverage of
the 90% intervals. Writes a figure of the medians and 90th percentiles by class
(default DIR/accuracy_by_class.png).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.campaign import CampaignSpec  # noqa: E402
from harness.campaign_folder import CampaignFolder  # noqa: E402
from workflows.coverage import CoverageCell, accuracy_table, class_cells, coverage_cells  # noqa: E402

#: Fewest returned values for a class to be drawn in the figure.
MIN_CLASS = 30


def read_documents(folder: Path) -> list[dict]:
    """The run documents of a coverage set's folder written so far."""
    spec = CampaignSpec.load(folder / "spec.json")
    ids = [r.id for r in spec.runs()]
    return list(CampaignFolder(folder).documents(ids))


def figure(cells: list[CoverageCell], png: Path) -> None:
    """Median (bar) and 90th percentile (tick) of the relative error by class, one panel per
    parameter, one bar per estimator."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = sorted({c.parameter for c in cells if c.returned})
    methods = sorted({c.method for c in cells if c.returned})
    classes = list(dict.fromkeys(c.set for c in cells))
    fig, axes = plt.subplots(len(params), 1, figsize=(11, 3.6 * len(params)), squeeze=False)
    width = 0.8 / max(1, len(methods))
    for ax, p in zip(axes[:, 0], params):
        drawn = False
        for k, m in enumerate(methods):
            xs, med, p90 = [], [], []
            for i, cl in enumerate(classes):
                c = next((c for c in cells if c.set == cl and c.method == m
                          and c.parameter == p), None)
                few = c is not None and c.returned < (1 if cl == "all" else MIN_CLASS)
                if c is None or few or c.median_rel_error is None:
                    continue
                xs.append(i + (k - (len(methods) - 1) / 2) * width)
                med.append(100 * c.median_rel_error)
                p90.append(100 * c.p90_rel_error)
            if not xs:
                continue
            drawn = True
            ax.bar(xs, med, width, label=m, color=f"C{k}")  # one colour per estimator
            ax.plot(xs, p90, "_", ms=12, mew=2, color=f"C{k}")
        ax.set_xticks(range(len(classes)))
        ax.set_xticklabels([cl.split("(")[-1].split(",")[0] if "(" in cl else "all"
                            for cl in classes], rotation=20, fontsize=8)
        ax.set_ylabel(f"|error| of {p} [%]")
        if drawn:
            ax.set_yscale("log")
            ax.legend(fontsize=8, ncol=len(methods))
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_title(f"{p}: median (bar) and 90th percentile (tick) of the relative error; "
                     f"all draws, and the classes with >= {MIN_CLASS} returned values",
                     fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", type=Path, help="a wells-test set folder of a coverage run")
    ap.add_argument("--png", type=Path, default=None)
    args = ap.parse_args(argv)
    docs = read_documents(args.folder)
    cells = coverage_cells(docs, "all") + class_cells(docs, "all")
    print(f"{args.folder}: {len(docs)} draws done")
    print(accuracy_table(cells))
    png = args.png or args.folder / "accuracy_by_class.png"
    figure(cells, png)
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
