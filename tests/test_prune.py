from amend.prune import stale_stages


def _lock(split_md5: str, model_md5: str) -> dict:
    """fold-split -> pretrain -> evaluate, and a baseline beside pretrain."""
    split = {"path": "data/folds/eth", "md5": split_md5}
    model = {"path": "models/pretrain/eth.pt", "md5": model_md5}
    return {
        "stages": {
            "fold-split@eth": {
                "params": {"params.yaml": {"data.derivative": "central"}},
                "outs": [split],
            },
            "pretrain@eth": {
                "deps": [{**split, "md5": "s0"}, {"path": "amend/train.py", "md5": "code"}],
                "params": {"params.yaml": {"seed": 0, "backbone": {"k": 20}}},
                "outs": [model, {"path": "metrics/folds/eth/ewta.json", "md5": "e"}],
            },
            "evaluate@eth": {
                "deps": [{**model, "md5": "m0"}],
                "params": {"params.yaml": {"seed": 0}},
                "outs": [{"path": "metrics/folds/eth/amend.json", "md5": "a"}],
            },
            "baseline@eth-trajectron": {
                "deps": [{**split, "md5": "s0"}],
                "params": {"params.yaml": {"seed": 0, "baselines.train.trajectron": {}}},
                "outs": [{"path": "metrics/folds/eth/trajectron.json", "md5": "t"}],
            },
        }
    }


PARAMS = {
    "seed": 0,
    "data": {"derivative": "central"},
    "backbone": {"k": 20},
    "baselines": {"train": {"trajectron": {}}},
}


def test_a_lock_of_the_params_setup_has_no_stale_stage():
    assert stale_stages(_lock("s0", "m0"), PARAMS) == set()


def test_a_stage_upstream_run_again_makes_it_and_its_downstream_stale():
    # the split ran again (another md5): pretrain and baseline read the old one; evaluate
    # reads pretrain's recorded model, yet pretrain is stale, so evaluate is too
    stale = stale_stages(_lock("s1", "m0"), PARAMS)
    assert stale == {"pretrain@eth", "evaluate@eth", "baseline@eth-trajectron"}


def test_other_or_missing_params_make_a_stage_stale():
    params = {**PARAMS, "seed": 1}
    assert stale_stages(_lock("s0", "m0"), params) == {
        "pretrain@eth",
        "evaluate@eth",
        "baseline@eth-trajectron",
    }
    no_key = {k: v for k, v in PARAMS.items() if k != "baselines"}
    assert stale_stages(_lock("s0", "m0"), no_key) == {"baseline@eth-trajectron"}
    nested = {**PARAMS, "backbone": {"k": 6}}
    assert stale_stages(_lock("s0", "m0"), nested) == {"pretrain@eth", "evaluate@eth"}


def test_the_protocol_param_makes_everything_downstream_of_the_split_stale():
    params = {**PARAMS, "data": {"derivative": "backward"}}
    assert stale_stages(_lock("s0", "m0"), params) == set(_lock("s0", "m0")["stages"])
