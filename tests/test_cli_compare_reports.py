"""amend.cli.compare_reports: the tables of two page folders, cell by cell."""

from amend.cli.compare_reports import compare, compare_page, tables

PAGE = """# Title

prose 1.23

| a | b |
|---|---|
| x | 1.00 |

## Section

| c |
|---|
| 2 |
"""


def test_tables_are_found_under_their_headings():
    found = tables(PAGE)
    assert found == {("Title", 0): [["a", "b"], ["x", "1.00"]], ("Section", 0): [["c"], ["2"]]}


def test_only_table_cells_count_as_differences():
    assert compare_page(PAGE, PAGE.replace("prose 1.23", "other prose")) == (6, [])
    cells, differences = compare_page(PAGE, PAGE.replace("| x | 1.00 |", "| x | 1.01 |"))
    assert cells == 6 and differences == ["table ('Title', 0) row 1 column 1: '1.00' -> '1.01'"]
    _, differences = compare_page(PAGE, PAGE.replace("| 2 |\n", ""))
    assert differences == ["table ('Section', 0): 2 rows, now 1"]


def test_a_folder_comparison_names_missing_pages(tmp_path):
    old, new = tmp_path / "old", tmp_path / "new"
    old.mkdir(), new.mkdir()
    (old / "t.md").write_text(PAGE)
    (new / "t.md").write_text(PAGE)
    text, same = compare(old, new)
    assert same and "| t.md | 2 | 6 | 0 |" in text and "Every cell is unchanged." in text
    (old / "gone.md").write_text(PAGE)
    text, same = compare(old, new)
    assert not same and "| gone.md | – | – | page missing |" in text
