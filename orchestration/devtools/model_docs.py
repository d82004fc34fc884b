"""The variables table of every FMU model's readme, generated from its declarations.

Each ``fmus/models/<name>.md`` holds, between the markers :data:`BEGIN` and :data:`END`, the
table of its FMU's variables (name, causality, type, unit, start, allowed range,
description) as :func:`variables_table` makes it from the model class. The tests compare
the two, so a readme cannot drift from the FMU; ``python -m
passive_arm.devtools.model_docs --update`` rewrites the tables after a change.
"""

from __future__ import annotations

import argparse
import importlib
import math

from passive_arm.fmus.build import discover_models

BEGIN = ("<!-- variables: generated from the declarations by "
         "`python -m passive_arm.devtools.model_docs --update` -->")
END = "<!-- end of variables -->"


def _number(value) -> str:
    if isinstance(value, float) and math.isfinite(value) and value == int(value) \
            and abs(value) < 1e15:
        return f"{value:.1f}"
    return f"{value:g}" if isinstance(value, float) else str(value)


def variables_table(model_class) -> str:
    """The Markdown table of a model class's variables."""
    rows = ["| variable | causality | type | unit | start | range | description |",
            "|---|---|---|---|---|---|---|"]
    for v in model_class.variables:
        start = "" if v.causality == "output" else _number(v.start)
        allowed = v.declared.range_text() if v.declared is not None else ""
        rows.append(f"| `{v.name}` | {v.causality} | {'Integer' if v.integer else 'Real'} | "
                    f"{v.unit or ''} | {start} | {allowed} | {v.description} |")
    return "\n".join(rows)


def _model_class(model):
    module = importlib.import_module(f"passive_arm.fmus.models.{model.name}")
    return getattr(module, model.model_identifier)


def generated(model) -> str:
    """The readme's text with its variables section regenerated."""
    text = model.readme.read_text()
    if BEGIN not in text or END not in text:
        raise ValueError(f"{model.readme}: no {BEGIN!r} ... {END!r} section")
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n\n{variables_table(_model_class(model))}\n\n{END}{tail}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help="rewrite the readmes")
    args = parser.parse_args(argv)
    stale = []
    for model in discover_models():
        text = generated(model)
        if text != model.readme.read_text():
            if args.update:
                model.readme.write_text(text)
                print(f"{model.readme}: updated")
            else:
                stale.append(str(model.readme))
    for path in stale:
        print(f"{path}: variables table out of date (run with --update)")
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
