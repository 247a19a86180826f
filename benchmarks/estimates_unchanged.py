"""Every method's estimates of a fixed set of records, bit for bit, for a change meant to leave
them as they were (a refactor). Compares two source trees, each run with its own interpreter:

    OLD/.venv/bin/python benchmarks/estimates_unchanged.py save old.json   # in the old tree
    NEW/.venv/bin/python benchmarks/estimates_unchanged.py save new.json   # in the new tree
    .venv/bin/python benchmarks/estimates_unchanged.py compare old.json new.json

``save`` runs the estimators its interpreter imports (the tree it is installed from) on Well B
cases 1 and 2 (600 s, ``harness.simulate_with_truth``), noise-free and at 10 dB with seeds 0
and 1: the hybrid and the observer on the whole record; the RDF, the ML estimator and the
baseline on its first 120 s; the hybrid's replay (``replay_fit`` at the RDF's mu_k) with its
scanned rows. Then the cases that take the other branches: the replay given a mu_k 2% low
(its search over the RDF's interval) and under zTorque at 10 dB (a flat fit), the observer on
a 120 s record, at 30 dB (its start-up stage's local scan), under zTorque and on steady
rotation, the ML estimator on steady rotation.
Every float is kept as its 64-bit ``repr`` (arrays as a SHA-256 of their bytes, shape and
dtype), wall times left out. ``compare`` prints each key that differs and exits 1 if any does.
``save`` takes about 75 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: Fields and keys that hold wall times, not results.
TIMES = {"runtime", "runtime_s", "elapsed"}
#: A point of the coverage prior where the string rotates steadily at 60 rpm
#: (tests/test_no_silent_numbers.py).
STEADY = {"mu_s": 0.381, "mu_k": 0.267, "bitDepth": 2341.0}


def plain(x: Any) -> Any:
    """``x`` as JSON: floats as their repr, arrays hashed, dataclasses and mappings by field."""
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        if a.dtype == object:
            return [plain(v) for v in a.tolist()]
        return {"array": hashlib.sha256(a.tobytes()).hexdigest(), "shape": list(a.shape),
                "dtype": str(a.dtype)}
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"type": type(x).__name__,
                **{f.name: plain(getattr(x, f.name)) for f in dataclasses.fields(x)
                   if f.name not in TIMES}}
    if isinstance(x, dict):
        return {str(k) if not isinstance(k, float) else repr(k): plain(v)
                for k, v in x.items() if k not in TIMES}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, (bool, str, int)) or x is None:
        return x
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    if isinstance(x, np.integer):
        return int(x)
    return f"<{type(x).__name__}>"


def rows_of(scans: Any) -> Any:
    """A replay's scanned rows ``mu_k -> row`` as (grid, cost), whatever type holds a row."""
    out = {}
    for k, row in (scans or {}).items():
        grid, cost = (row.grid, row.cost) if hasattr(row, "grid") else row
        out[repr(float(k))] = [plain(np.asarray(grid)), plain(np.asarray(cost))]
    return out


def replay(rec: Any, mu_k: float, interval: tuple[float, float]) -> Any:
    from estimators.hybrid.replay import replay_fit

    fit = replay_fit(rec, mu_k, interval)
    return {"mu_s": plain(fit.mu_s), "interval": plain(fit.interval), "reason": fit.reason,
            "residual_ratio": plain(fit.residual_ratio), "held_back": plain(fit.held_back),
            "mu_k": plain(fit.mu_k), "rows": rows_of(fit.rows), "coarse": rows_of(fit.coarse)}


def estimate(method: str, rec: Any) -> Any:
    from estimators import EstimationError, get_estimator

    try:
        return plain(get_estimator(method)(rec))
    except EstimationError as exc:
        return {"refused": str(exc)}


def save(path: Path) -> None:
    import estimators
    import harness
    from estimators.rdf import estimate as rdf_estimate
    from workflows.cases import CASES

    out: dict[str, Any] = {"tree": str(Path(estimators.__file__).resolve().parent.parent)}

    def put(key: str, value: Any) -> None:
        out[key] = value
        print(key, flush=True)

    for case in ("1", "2"):
        clean, _ = harness.simulate_with_truth(CASES[case].start_values, 600.0)
        for seed in (None, 0, 1):
            rec = clean if seed is None else harness.add_noise(clean, 10.0, seed)
            tag = f"case {case} {'clean' if seed is None else f'10 dB seed {seed}'}"
            for method in ("hybrid", "observer"):
                put(f"{tag} {method}", estimate(method, rec))
            head = rec.head(120.0, measured=True)
            for method in ("rdf", "ml", "baseline"):
                put(f"{tag} {method} 120 s", estimate(method, head))
            rdf = rdf_estimate(head)
            put(f"{tag} replay", replay(rec, rdf.mu_k, rdf.intervals["mu_k"]))
    case1 = CASES["1"]
    noisy = harness.add_noise(harness.simulate(case1.start_values, 120.0), 10.0, 0)
    put("case 1 10 dB replay at mu_k 2% low",
        replay(noisy, 0.98 * case1.mu_k, (0.96 * case1.mu_k, 1.003 * case1.mu_k)))
    ztorque = harness.simulate({**case1.start_values, "controlMode": "zTorque"}, 600.0)
    flat = harness.add_noise(ztorque.head(120.0), 10.0, 4)
    rdf = rdf_estimate(flat)
    put("case 1 zTorque 10 dB seed 4 replay", replay(flat, rdf.mu_k, rdf.intervals["mu_k"]))
    put("case 1 zTorque observer", estimate("observer", ztorque))
    for case in ("1", "2"):  # 30 dB: the start-up stage's local scan of mu_s alone
        clean = harness.simulate(CASES[case].start_values, 600.0)
        put(f"case {case} 30 dB seed 0 observer",
            estimate("observer", harness.add_noise(clean, 30.0, 0)))
    put("case 1 120 s observer", estimate("observer", noisy))
    steady, _ = harness.simulate_with_truth(STEADY, 600.0)
    put("steady observer", estimate("observer", steady))
    put("steady ml 120 s", estimate("ml", steady.head(120.0)))
    put("steady ml 120 s 10 dB seed 3", estimate("ml", harness.add_noise(steady.head(120.0),
                                                                          10.0, 3)))
    path.write_text(json.dumps(out, indent=1, sort_keys=True))
    print(f"wrote {len(out) - 1} results to {path}")


def differences(a: Any, b: Any, where: str = "") -> list[str]:
    """The paths at which two saved trees differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{where}/{k}: only in {'old' if k in a else 'new'}"
               for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += differences(a[k], b[k], f"{where}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: old {a!r}, new {b!r}"]


def compare(old: Path, new: Path) -> int:
    a, b = json.loads(old.read_text()), json.loads(new.read_text())
    a.pop("tree", None)
    b.pop("tree", None)
    diff = differences(a, b)
    for line in diff:
        print(line)
    same = sum(1 for k in a if k in b and not differences(a[k], b[k]))
    print(f"{same} of {len(a)} results identical bit for bit")
    return 1 if diff else 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("save", help="run this interpreter's estimators and save their results")
    s.add_argument("out", type=Path)
    c = sub.add_parser("compare", help="compare two saved results")
    c.add_argument("old", type=Path)
    c.add_argument("new", type=Path)
    args = p.parse_args()
    if args.command == "save":
        save(args.out)
        return 0
    return compare(args.old, args.new)


if __name__ == "__main__":
    sys.exit(main())
