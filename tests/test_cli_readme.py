"""amend.cli.readme: the README's results section is generated from reports/ and kept in sync."""

from __future__ import annotations

import pytest

from amend.cli.readme import END, START, results_section, update_readme


def test_section_is_the_protocols_page_demoted(tmp_path):
    reports = tmp_path / "reports"
    reports.mkdir()
    (reports / "protocols.md").write_text("# Protocols\n\nbody\n\n## detail\n\n| a |\n")
    section = results_section(reports)
    assert section == "### Protocols\n\nbody\n\n#### detail\n\n| a |\n"


def test_a_missing_page_names_the_file_and_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="protocols.md.*dvc repro report"):
        results_section(tmp_path)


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
