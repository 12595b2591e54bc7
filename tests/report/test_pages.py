from pathlib import Path

from amend.records import load_index, load_record
from amend.report.pages import FIGURES, PAGES, Inputs, build, fig2
from amend.report.run import Run, legacy_run
from tests.report.fixtures import NAMES

REPO = Path(__file__).resolve().parents[2]


def test_fig2_says_when_the_run_has_no_matrix_of_its_fold(tmp_path):
    matrix = REPO / "metrics" / "expert_cluster" / "hotel.csv"
    radar = fig2(Run({}, None, matrix=("hotel", matrix)))
    assert radar.axes[0].get_title().endswith("hotel test set")
    missing = fig2(Run({}, None, matrix=("hotel", tmp_path / "hotel.csv")))
    assert [t.get_text() for t in missing.texts] == ["No AMEND evaluation of hotel in this run"]
    assert not missing.axes
    none = fig2(Run({}, None, sources={}))
    assert "No experiment record of the legacy protocol" in none.texts[0].get_text()


def test_every_registered_page_builds_from_the_committed_records():
    # the committed records alone (no workspace run): the legacy protocol's pages and the
    # studies over records; this run is the legacy run again, to exercise its pages too
    folder = REPO / "experiments"
    index = load_index(folder)
    records = {name: load_record(folder / name) for name in index.names()}
    legacy = legacy_run(records, index.legacy, "hotel")
    inputs = Inputs(legacy, legacy, records, index, {}, seed=0, costs={}, names=NAMES)
    pages, figures = build(inputs)
    assert set(pages) == set(PAGES) and set(figures) == set(FIGURES)
    assert all(text.startswith("# ") for text in pages.values())
    assert "5-fold mean" in pages["seeds.md"] and "seed oracle" in pages["seed_oracle.md"]
    assert "◀" in pages["sweeps.md"]
