"""amend.readme: the README's results section is generated from reports/ and kept in sync."""

from __future__ import annotations

from pathlib import Path

import pytest

from amend.readme import END, START, results_section, update_readme


def _reports(root: Path) -> Path:
    reports = root / "reports"
    reports.mkdir()
    for page in ("table1", "protocols", "table2", "table3"):
        (reports / f"{page}.md").write_text(f"# {page} title\n\nbody of {page}\n\n## detail\n")
    (reports / "sweeps.md").write_text("# Sweeps\n\n## α\n\nrows\n")
    (reports / "seeds.md").write_text("# Seeds\n\nmean ± std\n")
    (reports / "intervals.md").write_text("# Intervals\n\n## fde\n\n0.5 [0.4, 0.6]\n")
    (reports / "timings.md").write_text("# Times\n\n| stage | hotel |\n")
    (reports / "table1_legacy.md").write_text("# Table I (LEGACY)\n\nlegacy rows\n")
    (reports / "table2_legacy.md").write_text("# Table II (LEGACY)\n\nvariant rows\n")
    (reports / "table3_legacy.md").write_text("# Table III (LEGACY)\n\nrouting rows\n")
    (reports / "intervals_legacy.md").write_text("# Intervals (LEGACY)\n\n## fde\n")
    return reports


def test_section_holds_every_page_demoted(tmp_path):
    section = results_section(_reports(tmp_path))
    for page in ("table1", "protocols", "table2", "table3"):
        assert f"### {page} title\n\nbody of {page}" in section
    assert "#### detail" in section and "\n# " not in section and "\n## " not in section
    assert "reports/fig2_radar.png" in section and "reports/sweeps.png" in section
    assert "### Seeds\n\nmean ± std" in section
    assert "### Intervals\n\n#### fde\n\n0.5 [0.4, 0.6]" in section
    assert "### Times\n\n| stage | hotel |" in section
    assert "### Table I (LEGACY)\n\nlegacy rows" in section
    assert "### Table II (LEGACY)\n\nvariant rows" in section
    assert "### Table III (LEGACY)\n\nrouting rows" in section
    assert "### Intervals (LEGACY)\n\n#### fde" in section
    assert "reports/fig2_radar_legacy.png" in section


def test_update_replaces_only_the_section_and_is_idempotent(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n\n{START}\nold numbers\n{END}\n\noutro\n")
    update_readme(readme, "new section\n")
    once = readme.read_text()
    assert once.startswith("intro\n\n") and once.endswith(f"{END}\n\noutro\n")
    assert "new section" in once and "old numbers" not in once
    update_readme(readme, "new section\n")
    assert readme.read_text() == once


def test_missing_markers_are_an_error_naming_the_file(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{START}\nno end marker\n")
    with pytest.raises(ValueError, match="README.md"):
        update_readme(readme, "x")
    assert readme.read_text() == f"intro\n{START}\nno end marker\n"  # untouched


def test_committed_readme_shows_the_committed_reports(repo):
    text = (repo / "README.md").read_text()
    generated = text.split(START)[1].split(END)[0]
    assert generated == f"\n\n{results_section(repo / 'reports')}\n", (
        "README.md's results section is stale: run `make readme`"
    )
