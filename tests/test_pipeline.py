"""Real ``dvc repro`` in a temporary copy of the project (tests/pipeline.py), with MLflow in a
temporary store."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from amend.data.raw import SCENES

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

from mlflow.tracking import MlflowClient  # noqa: E402

from tests.pipeline import (  # noqa: E402
    DVC,
    STUDENTS,
    VENV_BIN,
    check,
    execute,
    mlflow_runs,
    table_page,
)


def test_fold_split_outputs(reproduced: dict) -> None:
    root = reproduced["root"]
    raw = [p for p in (root / "data" / "raw").rglob("*") if p.is_file()]
    assert len(raw) == 24
    out = root / "data" / "folds" / "univ"
    for name in ("train.npz", "val.npz", "test.npz", "test_index.csv"):
        assert (out / name).is_file(), name

    with np.load(out / "test.npz", allow_pickle=False) as test:
        scene, frame, track = test["scene"], test["frame"], test["track"]
        difficulty = test["difficulty"]
    index = pd.read_csv(out / "test_index.csv")
    assert list(index.columns) == ["scene", "frame", "track", "difficulty"]
    assert len(index) == len(frame) > 0
    # same samples in the same order as test.npz
    assert index["scene"].tolist() == [SCENES[i] for i in scene]
    assert index["frame"].tolist() == frame.tolist()
    assert index["track"].tolist() == track.tolist()
    np.testing.assert_allclose(index["difficulty"], difficulty, rtol=1e-6, atol=1e-7)


def test_fold_split_runs_are_tracked(reproduced: dict) -> None:
    runs = mlflow_runs(reproduced["uri"])
    parents = [r for r in runs if r.data.tags.get("amend.role") == "pipeline"]
    assert len(parents) == 1
    children = {r.info.run_name: r for r in runs if r is not parents[0]}
    assert set(children) == {"fetch", "fold-split@univ"}
    for child in children.values():
        assert child.data.tags["mlflow.parentRunId"] == parents[0].info.run_id
        assert child.info.status == "FINISHED"
    split = children["fold-split@univ"]
    with np.load(reproduced["root"] / "data/folds/univ/test.npz", allow_pickle=False) as test:
        n_test = len(test["frame"])
    assert split.data.metrics["test.n_samples"] == n_test
    assert split.data.tags["amend.fold"] == "univ"
    assert split.data.params["data.radius_m"] == "3.0"
    assert children["fetch"].data.metrics["n_files"] == 24


def test_a_second_repro_runs_nothing(reproduced: dict) -> None:
    root, env, uri = reproduced["root"], reproduced["env"], reproduced["uri"]
    before = len(mlflow_runs(uri))
    again = check(execute([DVC, "repro", "fold-split@univ"], root, env))
    assert "Running stage" not in again.stdout
    status = check(execute([DVC, "status", "--with-deps", "fold-split@univ"], root, env))
    assert "up to date" in status.stdout
    assert len(mlflow_runs(uri)) == before


def test_invalid_params_stop_the_stage_before_any_output(reproduced: dict) -> None:
    root, env, uri = reproduced["root"], reproduced["env"], reproduced["uri"]
    params_path = root / "params.yaml"
    original = params_path.read_text()
    params = yaml.safe_load(original)
    params["data"]["radius_m"] = -1.0  # a param fold-split declares
    params_path.write_text(yaml.safe_dump(params))
    before = len(mlflow_runs(uri))
    try:
        out = root / "data" / "folds" / "univ-invalid"
        args = ["--fold", "univ", "--raw", "data/raw", "--out", str(out)]
        result = execute([str(VENV_BIN / "python"), "-m", "stages.fold_split", *args], root, env)
        assert result.returncode != 0
        assert "data.radius_m" in result.stderr
        assert not out.exists()
        forced = execute([DVC, "repro", "-f", "-s", "fold-split@univ"], root, env)
        assert forced.returncode != 0
        assert "data.radius_m" in forced.stdout + forced.stderr
        assert len(mlflow_runs(uri)) == before  # refused before any MLflow run was opened
    finally:
        params_path.write_text(original)
        # `repro -f` removed the old outputs before running; put them back from the cache
        check(execute([DVC, "checkout", "fold-split@univ"], root, env))
    status = check(execute([DVC, "status", "--with-deps", "fold-split@univ"], root, env))
    assert "up to date" in status.stdout


AMEND_STAGES = ("pretrain", "cluster", "experts", "rank", "router", "evaluate")
C_READERS = ("ensemble", "soft-router", "diagnose")


@pytest.mark.slow
def test_pretrain_through_dvc(amend_run: dict) -> None:
    import json

    from amend.models.registry import load_backbone

    root, uri = amend_run["root"], amend_run["uri"]
    assert "Running stage 'fold-split@univ'" not in amend_run["stdout"]  # params unrelated
    fold = json.loads((root / "metrics/folds/univ/ewta.json").read_text())
    with np.load(root / "data/folds/univ/test.npz", allow_pickle=False) as test:
        assert fold["n_test"] == len(test["frame"])
    block = fold["ewta"]
    assert set(block) == {"all", "top1", "top3", "top5", "var97"}
    assert all(0 < block[row][m] < 20 for row in block for m in ("ade", "fde"))
    assert block["top1"]["fde"] > block["all"]["fde"]  # the tail is harder than the average
    summary = json.loads((root / "metrics/summary.json").read_text())
    assert summary["mean"]["ewta"] == summary["weighted"]["ewta"] == block  # one fold
    assert summary["protocol"] == {"derivative": "backward", "leaking": False}
    assert "Traj++ EWTA" in (root / "reports/table1.md").read_text()
    assert len(pd.read_csv(root / "plots/pretrain/univ.csv")) == 1
    load_backbone(root / "models/pretrain/univ.pt")  # state_dict + config, weights only

    runs = {r.info.run_name: r for r in mlflow_runs(uri)}
    client = MlflowClient(tracking_uri=uri)
    pretrain = runs["pretrain@univ"]
    assert [m.step for m in client.get_metric_history(pretrain.info.run_id, "val_fde")] == [1]
    assert pretrain.data.params["train.max_steps"] == "1"


@pytest.mark.slow
def test_baselines_through_dvc(amend_run: dict) -> None:
    import json

    from amend.models.registry import backbone_module, load_backbone

    root, uri = amend_run["root"], amend_run["uri"]
    ewta = json.loads((root / "metrics/folds/univ/ewta.json").read_text())
    for method in amend_run["params"]["baselines"]["methods"]:
        assert f"Running stage 'baseline@univ-{method}'" in amend_run["stdout"]
        fold = json.loads((root / f"metrics/folds/univ/{method}.json").read_text())
        assert set(fold) == {"n_test", method} and fold["n_test"] == ewta["n_test"]
        assert set(fold[method]) == set(ewta["ewta"])
        assert len(pd.read_csv(root / f"plots/baseline/univ/{method}.csv")) == 1
        model = load_backbone(root / f"models/baseline/univ/{method}.pt")
        assert type(model) is backbone_module(method).MODEL
        summary = json.loads((root / "metrics/summary.json").read_text())
        assert summary["mean"][method] == fold[method]  # one fold
        run = {r.info.run_name: r for r in mlflow_runs(uri)}[f"baseline@univ/{method}"]
        assert run.data.params["backbone.name"] == method
        assert run.data.tags["amend.part"] == method
    table = pd.read_csv(root / "reports/table1.csv")  # long format: a number per cell
    univ = table[(table["scope"] == "univ") & (table["protocol"] == "leak-free")]
    contrastive = univ[(univ["method"] == "contrastive") & (univ["column"] == "all")].iloc[0]
    assert contrastive["fde"] == pytest.approx(fold["contrastive"]["all"]["fde"])


@pytest.mark.slow
def test_fend_stages_through_dvc(amend_run: dict) -> None:
    import json

    root, uri = amend_run["root"], amend_run["uri"]
    for stage in ("fend-autoencoder", "fend-classes", "fend"):
        assert f"Running stage '{stage}@univ'" in amend_run["stdout"], stage
    with np.load(root / "models/fend/univ/classes.npz", allow_pickle=False) as classes:
        labels = classes["train_labels"]
    with np.load(root / "data/folds/univ/train.npz", allow_pickle=False) as train:
        assert labels.shape == (len(train["first"]), 2)
    assert labels[:, 0].max() == 1 and labels[:, 1].max() == 2  # granularities 2 and 3
    sizes = json.loads((root / "metrics/fend/univ.json").read_text())
    assert sizes["classes2"]["min_size"] + sizes["classes2"]["max_size"] == len(labels)
    fold = json.loads((root / "metrics/folds/univ/fend.json").read_text())
    assert set(fold) == {"n_test", "fend"}
    assert len(pd.read_csv(root / "plots/fend/univ/autoencoder.csv")) == 1
    table = pd.read_csv(root / "reports/table1.csv")
    assert "fend" in set(table.loc[table["scope"] == "univ", "method"])
    assert "FEND (re-implemented)" in (root / "reports/table1.md").read_text()
    runs = {r.info.run_name: r for r in mlflow_runs(uri)}
    for name in ("fend-autoencoder@univ", "fend-classes@univ", "fend@univ"):
        assert runs[name].info.status == "FINISHED", name
    assert runs["fend@univ"].data.params["train.lr"] == "0.003"  # FEND's own schedule
    assert runs["fend-autoencoder@univ"].data.params["fend.autoencoder_samples"] == "512"


@pytest.mark.slow
def test_amend_stages_through_dvc(amend_run: dict) -> None:
    import json

    root = amend_run["root"]
    for stage in AMEND_STAGES:
        assert f"Running stage '{stage}@univ'" in amend_run["stdout"], stage
    with np.load(root / "models/cluster/univ.npz", allow_pickle=False) as clusters:
        assert clusters["centroids"].shape == (2, 64)  # basis latent
        assert clusters["latent_centroids"].shape == (2, 64)
        train_labels = clusters["train_labels"]
    cluster = json.loads((root / "metrics/cluster/univ.json").read_text())
    assert sum(cluster["train_size"].values()) == len(train_labels)
    assert {p.name for p in (root / "plots/cluster/univ").iterdir()} == {
        "latent_projection.png",
        "mean_future.png",
    }
    assert sorted(p.name for p in (root / "models/experts/univ").iterdir()) == [
        "expert0.pt",
        "expert1.pt",
    ]
    rank = json.loads((root / "metrics/rank/univ.json").read_text())
    assert sum(rank["train"]["c_best_share"].values()) == pytest.approx(1.0)
    router = json.loads((root / "metrics/router/univ.json").read_text())
    assert 0 <= router["val_accuracy"] <= 1

    fold = json.loads((root / "metrics/folds/univ/amend.json").read_text())
    methods = {"amend", "amend_router", "amend_cluster", "amend_random", "amend_oracle"}
    assert methods < set(fold)
    assert fold["amend"] == fold["amend_router"]  # route.method: router
    for method in methods - {"amend"}:  # the oracle is a lower bound of every selection
        assert fold["amend_oracle"]["all"]["fde"] <= fold[method]["all"]["fde"] + 1e-6
    accuracy = fold["routing_accuracy"]
    assert set(accuracy) == {"router", "cluster", "random"}
    assert all(0 <= v[m] <= 1 for v in accuracy.values() for m in ("ade", "fde"))
    val = json.loads((root / "metrics/val/univ.json").read_text())
    with np.load(root / "data/folds/univ/val.npz", allow_pickle=False) as split:
        n_val = len(split["frame"])
    assert {"amend", "amend_oracle", "ewta"} < set(val) and val["n_val"] == n_val
    matrix = pd.read_csv(root / "metrics/expert_cluster/univ.csv")
    assert len(matrix) == 4 and matrix["n"].sum() == 2 * fold["n_test"]

    summary = json.loads((root / "metrics/summary.json").read_text())
    assert summary["mean"]["routing_accuracy"] == accuracy  # one fold
    assert summary["setup"]["cluster.n_clusters"] == 2
    assert "AMEND" in (root / "reports/table1.md").read_text()
    assert "| AMEND | this run, leak-free |" in table_page(root / "reports/protocols.md")
    assert "this run" in (root / "reports/table2.md").read_text()
    assert "paper" in (root / "reports/table3.md").read_text()
    assert (root / "reports/fig2_radar.png").stat().st_size > 0
    # the legacy protocol's pages, from the copied experiment records
    for page in ("table2_legacy.md", "table3_legacy.md", "intervals_legacy.md"):
        assert "LEAKING" in (root / "reports" / page).read_text(), page
    assert (root / "reports/fig2_radar_legacy.png").stat().st_size > 0


BEYOND_METHODS = {"weighted": "weighted", "ensemble": "ensemble", "soft-router": "soft_router"}
BEYOND_METHODS["seed-ensemble"] = "seed_ensemble"
BEYOND_METHODS |= {f"distill@univ-{s}": f"distilled_{s}" for s in STUDENTS}


@pytest.mark.slow
def test_beyond_stages_through_dvc(amend_run: dict) -> None:
    import json

    from amend.io import load_errors

    root, params = amend_run["root"], amend_run["params"]
    ewta = json.loads((root / "metrics/folds/univ/ewta.json").read_text())
    _, ewta_errors = load_errors(root / "metrics/folds/univ/ewta.npz")
    for stage, method in BEYOND_METHODS.items():
        name = stage if "@" in stage else f"{stage}@univ"
        assert f"Running stage '{name}'" in amend_run["stdout"], stage
        fold = json.loads((root / f"metrics/folds/univ/{method}.json").read_text())
        assert set(fold) == {"n_test", method} and fold["n_test"] == ewta["n_test"]
        difficulty, errors = load_errors(root / f"metrics/folds/univ/{method}.npz")
        assert errors[method][1].mean().item() == pytest.approx(fold[method]["all"]["fde"])
        assert not torch.equal(errors[method][1], ewta_errors["ewta"][1])  # another model
    with (
        np.load(root / "models/ensemble/univ.npz") as teacher,
        np.load(root / "data/folds/univ/train.npz") as train,
    ):
        assert teacher["train"].shape == (len(train["frame"]), 20, 12, 2)
        with np.load(root / "models/seed_ensemble/univ.npz") as seeds:
            assert seeds["train"].shape == teacher["train"].shape
    members = params["beyond"]["seed_ensemble"]["members"]
    assert len(list((root / "models/seed_ensemble/univ").glob("seed*.pt"))) == members - 1
    choices = {
        "weighted": ("chosen", params["beyond"]["weighted"]["betas"]),
        "soft_router": ("chosen_tau_m", params["beyond"]["soft_router"]["temperatures_m"]),
    }
    for name, (key, candidates) in choices.items():
        choice = json.loads((root / f"metrics/beyond/univ/{name}.json").read_text())
        scores = {float(c): s for c, s in choice["val_top5_score"].items()}
        assert set(scores) == set(candidates) and choice[key] == min(scores, key=scores.get)
    for student in params["beyond"]["distill"]["students"]:
        score = json.loads((root / f"metrics/beyond/univ/distilled_{student}.json").read_text())
        assert score["val_top5_score"] > 0
    diagnose = json.loads((root / "metrics/beyond/univ/diagnose.json").read_text())
    assert diagnose["n_experts"] == 2
    for features in ("latent", "past"):
        assert all(0 <= v <= 1 for v in diagnose["learnability"][features].values())
    gap = diagnose["train_gap_m"]
    assert 0 <= gap["q10"] <= gap["q50"] <= gap["q90"] and 0 <= gap["below_0.1m"] <= 1
    with (
        np.load(root / "metrics/beyond/univ/labels.npz") as labels,
        np.load(root / "models/rank/univ.npz") as rank,
    ):
        assert np.array_equal(labels["val_c_best"], rank["val_c_best"])


@pytest.mark.slow
def test_exported_predictions_score_exactly_as_the_pipeline(amend_run, tmp_path) -> None:
    import json

    root, env = amend_run["root"], amend_run["env"]
    python = str(VENV_BIN / "python")
    exported = tmp_path / "ewta.npz"
    export = ["-m", "amend.cli.predict", "models/pretrain/univ.pt", "--fold", "univ"]
    check(execute([python, *export, "--out", str(exported)], root, env))
    with np.load(exported) as arrays:
        order = np.random.default_rng(0).permutation(len(arrays["frame"]))
        shuffled = {key: arrays[key][order] for key in arrays.files}
    np.savez(tmp_path / "mine.npz", **shuffled)
    out = root / "metrics/folds/univ/mine.json"
    command = [python, "-m", "amend.cli.score", str(tmp_path / "mine.npz"), "--fold", "univ"]
    try:
        scored = check(execute([*command, "--out", str(out)], root, env))
        ewta = json.loads((root / "metrics/folds/univ/ewta.json").read_text())
        assert json.loads(out.read_text()) == {"n_test": ewta["n_test"], "mine": ewta["ewta"]}
        paired = re.search(r"\| mine − Traj\+\+ EWTA +\|([^\n]*)", scored.stdout).group(1)
        assert set(re.split(r" *\| *", paired.strip(" |"))) == {"+0.00 [+0.00, +0.00]"}
    finally:
        out.unlink(missing_ok=True)
        out.with_suffix(".npz").unlink(missing_ok=True)


def _experiment(root: Path, env: dict, name: str, *args: str) -> subprocess.CompletedProcess:
    """``dvc exp run --temp`` of the committed workspace, then its record."""
    check(execute([DVC, "exp", "run", "--temp", "-n", name, *args], root, env, timeout=900))
    record = [str(VENV_BIN / "python"), "-m", "amend.cli.record", name, "--into", "table2"]
    return check(execute([*record, "--targets", args[-1]], root, env))


@pytest.mark.slow
def test_an_experiment_runs_apart_and_comes_back_as_a_record(amend_run: dict) -> None:
    import json

    root, env = amend_run["root"], amend_run["env"]
    git = ["git", "-c", "user.name=amend-tests", "-c", "user.email=tests@amend.invalid"]
    check(execute([*git, "add", "-A"], root, env))
    check(execute([*git, "commit", "-q", "-m", "the tiny run"], root, env))
    head = check(execute(["git", "rev-parse", "HEAD"], root, env)).stdout.strip()
    watched = ["params.yaml", "dvc.lock", "reports/table2.md"]
    watched += [f"metrics/folds/univ/{method}.json" for method in ("ewta", "amend")]
    before = {path: (root / path).read_bytes() for path in watched}

    # α changes the experts and everything after them; up to rank only, the router and
    # evaluate stages keep the baseline's lock entries: their outputs are of another setup
    _experiment(root, env, "alpha-rank", "-S", "expert.alpha=0.25", "rank@univ")
    assert {path: (root / path).read_bytes() for path in watched} == before  # untouched
    record = root / "experiments/alpha-rank"
    assert (record / "folds/univ/ewta.json").read_bytes() == before["metrics/folds/univ/ewta.json"]
    assert not (record / "folds/univ/amend.json").exists()
    assert not (record / "val").exists() and not (record / "expert_cluster").exists()
    assert (record / "plots/experts/univ/expert0.csv").is_file()  # the experts ran
    meta = yaml.safe_load((record / "record.yaml").read_text())
    assert meta["params"] == {"expert.alpha": 0.25} and meta["targets"] == ["rank@univ"]
    assert meta["baseline_commit"] == head and len(meta["dvc_exp_rev"]) == 40
    summary = json.loads((record / "summary.json").read_text())
    assert "ewta" in summary["mean"] and "amend" not in summary["mean"]
    assert summary["setup"]["expert.alpha"] == 0.25

    # the same α up to evaluate: the experts and ranking come from DVC's run cache
    run = _experiment(root, env, "alpha-eval", "-S", "expert.alpha=0.25", "evaluate@univ")
    assert "recorded alpha-eval" in run.stdout
    record = root / "experiments/alpha-eval"
    assert {p.name for p in (record / "folds/univ").iterdir()} >= {"amend.json", "amend.npz"}
    assert (record / "val/univ.json").is_file() and (record / "expert_cluster/univ.csv").is_file()
    index = yaml.safe_load((root / "experiments/index.yaml").read_text())
    assert index["table2"][-2:] == ["alpha-rank", "alpha-eval"]
    check(execute([DVC, "repro", "-s", "report"], root, env))
    assert "| experiment alpha-eval | AMEND |" in table_page(root / "reports/table2.md")


@pytest.mark.slow
def test_every_metrics_file_has_its_per_sample_errors_and_intervals(amend_run: dict) -> None:
    import json

    from amend.io import load_errors

    root = amend_run["root"]
    folder = root / "metrics/folds/univ"
    with np.load(root / "data/folds/univ/test.npz", allow_pickle=False) as test:
        test_difficulty = test["difficulty"]
    assert {p.stem for p in folder.glob("*.npz")} == {p.stem for p in folder.glob("*.json")}
    for path in folder.glob("*.json"):
        metrics = json.loads(path.read_text())
        difficulty, errors = load_errors(path.with_suffix(".npz"))
        assert np.array_equal(difficulty.numpy(), test_difficulty)
        blocks = {key for key in metrics if key not in ("n_test", "routing_accuracy")}
        assert set(errors) == blocks, path.name
        for method, (ade, fde) in errors.items():  # each block is its errors' mean
            assert metrics[method]["all"]["ade"] == pytest.approx(ade.mean().item(), rel=1e-5)
            assert metrics[method]["all"]["fde"] == pytest.approx(fde.mean().item(), rel=1e-5)
    intervals = table_page(root / "reports/intervals.md")
    assert "| univ | AMEND − Traj++ EWTA |" in intervals
    assert "| univ | Contrastive (CFTP) |" in intervals
    timings = table_page(root / "reports/timings.md")
    for stage in ("pretrain", "experts", "router", "AMEND part", "fend", "baseline@contrastive"):
        assert f"| {stage} | " in timings, stage


@pytest.mark.slow
def test_amend_stages_are_tracked(amend_run: dict) -> None:
    root, uri = amend_run["root"], amend_run["uri"]
    runs = {r.info.run_name: r for r in mlflow_runs(uri)}
    for name in ("cluster@univ", "rank@univ", "router@univ", "evaluate@univ", "report"):
        assert runs[name].info.status == "FINISHED", name
    client = MlflowClient(tracking_uri=uri)
    for c in range(2):
        expert = runs[f"experts@univ/expert{c}"]
        assert expert.data.tags["amend.part"] == f"expert{c}"
        assert expert.data.params["expert"] == str(c)
        assert len(client.get_metric_history(expert.info.run_id, "val_fde")) == 1
    assert "plots/latent_projection.png" in {
        a.path for a in client.list_artifacts(runs["cluster@univ"].info.run_id, "plots")
    }
    parent = client.get_run(runs["report"].data.tags["mlflow.parentRunId"])
    assert parent.data.tags["amend.role"] == "pipeline"
    assert parent.data.params["expert.alpha"] == str(amend_run["params"]["expert"]["alpha"])
    summary = yaml.safe_load((root / "metrics/summary.json").read_text())
    assert parent.data.metrics["mean.amend.all.fde"] == pytest.approx(
        summary["mean"]["amend"]["all"]["fde"]
    )


def _changed(root: Path, env: dict[str, str]) -> set[str]:
    import json

    status = check(execute([DVC, "status", "--json"], root, env))
    return set(json.loads(status.stdout)) - {"report"}  # the report always runs


@pytest.mark.slow
@pytest.mark.parametrize(
    ("key", "value", "stages"),
    [
        ("expert.alpha", 1.0, {"experts@univ"}),
        ("route.method", "cluster", {"evaluate@univ"}),
        # and Table IV's stages that read C (beyond.folds=[univ] in the tiny run)
        ("cluster.n_clusters", 3, {f"{s}@univ" for s in (*AMEND_STAGES[1:], *C_READERS)}),
        ("cluster.basis", "trajectory", {"cluster@univ"}),
        ("fend.granularities", [2, 4], {"fend-classes@univ"}),  # the autoencoder stays
        ("fend.epochs", 2, {"fend@univ"}),
    ],
)
def test_a_param_change_reruns_only_its_stages(amend_run, key, value, stages) -> None:
    # dvc status names the stages whose own params changed; the stages downstream of them
    # follow through their changed inputs, while data and pretraining stay cached.
    root, env = amend_run["root"], amend_run["env"]
    path = root / "params.yaml"
    original = path.read_text()
    params = yaml.safe_load(original)
    section, name = key.split(".")
    params[section][name] = value
    path.write_text(yaml.safe_dump(params))
    try:
        assert _changed(root, env) == stages
    finally:
        path.write_text(original)
    assert _changed(root, env) == set()
