"""Compare the tables of two folders of report pages cell by cell.

    python -m amend.cli.compare_reports OLD NEW [--out FILE.md]

Every markdown table of every ``*.md`` page in OLD is matched with the table at the same
place (page, heading, order under it) in NEW, row by row and cell by cell; prose is not
compared. Prints (and with --out writes) a summary per page and every cell that differs,
and exits non-zero if any table or cell differs or is missing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from amend.io import atomic_path

Table = list[list[str]]


def tables(markdown: str) -> dict[tuple[str, int], Table]:
    """{(heading, n): the n-th table under that heading} of a markdown page; a table is
    its rows of cells, the separator line dropped."""
    found: dict[tuple[str, int], Table] = {}
    heading, count, current = "", 0, None
    for line in markdown.splitlines() + [""]:
        if line.startswith("|"):
            if current is None:
                current = []
            if not set(line) <= set("|-: "):
                current.append([cell.strip() for cell in line.strip().strip("|").split("|")])
            continue
        if current is not None:
            found[(heading, count)] = current
            count, current = count + 1, None
        if line.startswith("#"):
            heading, count = line.lstrip("#").strip(), 0
    return found


def compare_page(old: str, new: str) -> tuple[int, list[str]]:
    """(cells compared, differences) between the tables of two versions of a page."""
    old_tables, new_tables = tables(old), tables(new)
    cells, differences = 0, []
    for key, before in old_tables.items():
        after = new_tables.get(key)
        if after is None:
            differences.append(f"table {key} missing")
            continue
        if len(before) != len(after):
            differences.append(f"table {key}: {len(before)} rows, now {len(after)}")
        for r, (row_before, row_after) in enumerate(zip(before, after, strict=False)):
            for c, (a, b) in enumerate(zip(row_before, row_after, strict=False)):
                cells += 1
                if a != b:
                    differences.append(f"table {key} row {r} column {c}: {a!r} -> {b!r}")
            if len(row_before) != len(row_after):
                differences.append(
                    f"table {key} row {r}: {len(row_before)} cells, now {len(row_after)}"
                )
    differences += [f"table {key} is new" for key in new_tables.keys() - old_tables.keys()]
    return cells, differences


def compare(old: Path, new: Path) -> tuple[str, bool]:
    """The comparison report of two page folders and whether every cell is unchanged."""
    lines, same = [f"# Report pages compared cell by cell: `{old}` against `{new}`", ""], True
    lines += ["| page | tables | cells compared | differences |", "|---|---|---|---|"]
    details = []
    for page in sorted(p.name for p in old.glob("*.md")):
        if not (new / page).is_file():
            lines.append(f"| {page} | – | – | page missing |")
            same = False
            continue
        before, after = (old / page).read_text(), (new / page).read_text()
        cells, differences = compare_page(before, after)
        lines.append(f"| {page} | {len(tables(before))} | {cells} | {len(differences)} |")
        details += [f"- {page}: {d}" for d in differences]
        same = same and not differences
    return "\n".join(lines + [""] + (details or ["Every cell is unchanged."])) + "\n", same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    text, same = compare(args.old, args.new)
    print(text, end="")
    if args.out:
        with atomic_path(args.out) as tmp:
            tmp.write_text(text)
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
