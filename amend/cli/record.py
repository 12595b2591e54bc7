"""Export a finished DVC experiment as a record ``experiments/<name>/`` the report reads.

    python -m amend.cli.record NAME [--into GROUP ...] [--key KEY] [--targets T ...]
                               [--started ISO-TIME] [--root .]

What a record holds and how it is read: ``amend/export.py``. GROUP adds the record to
``experiments/index.yaml``: ``table2``, ``sweeps/<id>`` (with ``--key``, the swept
parameter), ``seeds/<id>``, ``beyond/<fold>`` (Table IV's seeds of a fold), ``explore``
(Table IV's forms and students tried on validation), or ``legacy`` (each method file of
each of its folds becomes that fold's legacy source).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from amend.export import EXPERIMENTS, export
from amend.records import add_to_index


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("name")
    parser.add_argument("--into", action="append", default=[], metavar="GROUP")
    parser.add_argument("--key", help="the swept parameter of --into sweeps/<id>")
    parser.add_argument("--targets", nargs="*", default=[])
    parser.add_argument("--started", help="when the experiment started (ISO 8601)")
    parser.add_argument("--root", type=Path, default=Path("."))
    args = parser.parse_args()
    record = export(args.root.resolve(), args.name, args.targets, args.started)
    add_to_index(args.root / EXPERIMENTS, record, args.into, args.key)
    print(f"recorded {args.name} in {record}")


if __name__ == "__main__":
    main()
