"""Reference results: each FMU's default experiment, simulated and compared.

Every model ``fmus/models/<name>.py`` has ``<name>_ref.csv`` beside it, the outputs of its
default experiment (inputs at their start values), produced by :func:`simulate_default`
from the FMU itself. The tests re-simulate every FMU and compare against it, so a change in
behaviour is a failing test until the reference is regenerated on purpose with
``python -m passive_arm.devtools.references --update``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, write_csv

RTOL = 1e-6
ATOL = 1e-9


def output_names(fmu_path: Path) -> list[str]:
    """The FMU's output variables, in model-description order."""
    md = read_model_description(str(fmu_path))
    return [v.name for v in md.modelVariables if v.causality == "output"]


def simulate_default(fmu_path: Path) -> np.ndarray:
    """Simulate the FMU's default experiment; a structured array of time and outputs."""
    return simulate_fmu(str(fmu_path), output=output_names(fmu_path),
                        validate=False)


def write_reference(result: np.ndarray, path: Path) -> None:
    """Write a result as the reference CSV (written whole, then renamed)."""
    partial = Path(path).with_suffix(".partial")
    write_csv(str(partial), result)
    partial.replace(path)


def compare(result: np.ndarray, reference_path: Path, rtol: float = RTOL,
            atol: float = ATOL) -> list[str]:
    """Differences between a result and a reference CSV, one line per mismatching signal."""
    reference = read_csv(str(reference_path))
    problems = []
    missing = set(reference.dtype.names) - set(result.dtype.names)
    if missing:
        problems.append(f"signals missing from the result: {sorted(missing)}")
    if len(reference) != len(result):
        return problems + [f"{len(result)} samples, reference has {len(reference)}"]
    for name in reference.dtype.names:
        if name in missing:
            continue
        got, want = np.asarray(result[name], float), np.asarray(reference[name], float)
        bad = ~np.isclose(got, want, rtol=rtol, atol=atol)
        if bad.any():
            k = int(np.argmax(bad))
            problems.append(f"{name}: {int(bad.sum())} samples differ, first at "
                            f"t={reference['time'][k]:.6g}: {got[k]!r} != {want[k]!r}")
    return problems


def main(argv: list[str] | None = None) -> int:
    from passive_arm.fmus.build import build_fmu, discover_models

    parser = argparse.ArgumentParser(description="Check or regenerate reference results")
    parser.add_argument("--update", action="store_true",
                        help="overwrite each model's <name>_ref.csv with a fresh result")
    parser.add_argument("models", nargs="*", help="model folder names (default: all)")
    args = parser.parse_args(argv)
    failures = 0
    with tempfile.TemporaryDirectory() as out:
        for model in discover_models():
            if args.models and model.name not in args.models:
                continue
            result = simulate_default(build_fmu(model, Path(out)))
            if args.update:
                write_reference(result, model.reference)
                print(f"{model.name}: wrote {model.reference}")
                continue
            problems = (compare(result, model.reference) if model.reference.is_file()
                        else [f"no reference at {model.reference}"])
            failures += bool(problems)
            print(f"{model.name}: " + ("ok" if not problems else "; ".join(problems)))
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
