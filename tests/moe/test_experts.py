import torch

from amend.config.backbone import BackboneConfig
from amend.config.expert import ExpertConfig
from amend.config.params import load_params
from amend.config.train import TrainConfig
from amend.models.registry import build_backbone
from amend.moe.experts import expert_weights, new_expert, train_expert, train_experts


def test_eq1_weights():
    labels = torch.tensor([0, 1, 2, 1])
    assert expert_weights(labels, 1, 0.5).tolist() == [0.5, 1.5, 0.5, 1.5]
    assert expert_weights(labels, 1, 0.0).tolist() == [1.0, 1.0, 1.0, 1.0]  # all alike
    assert expert_weights(labels, 1, 1.0).tolist() == [0.0, 2.0, 0.0, 2.0]  # disjoint


def test_expert_init_from_scratch_or_pretrained(repo):
    params = load_params(repo / "params.yaml")
    torch.manual_seed(0)
    pretrained = build_backbone(BackboneConfig()).state_dict()
    for init, equal in (("pretrained", True), ("scratch", False)):
        setup = params.model_copy(update={"expert": ExpertConfig(init=init)})
        state = new_expert(setup, pretrained).state_dict()
        assert all(torch.equal(state[k], v) for k, v in pretrained.items()) is equal


def test_experts_trained_in_workers_equal_each_trained_here(hotel, repo):
    params = load_params(repo / "params.yaml")
    tiny = TrainConfig(max_steps=12, batch_size=128, ewta_patience=1, stop_patience=1)
    params = params.model_copy(
        update={"train": tiny, "cluster": params.cluster.model_copy(update={"n_clusters": 2})}
    )
    train, val = hotel.select(slice(0, 512)), hotel.select(slice(512, 768))
    labels = {"train": torch.arange(512) % 2, "val": torch.arange(256) % 2}
    pretrained = build_backbone(params.backbone).state_dict()
    parallel = train_experts(train, val, labels, pretrained, params, processes=2)
    threads = torch.get_num_threads()
    here = [train_expert(c, train, val, labels, pretrained, params) for c in range(2)]
    torch.set_num_threads(threads)  # train_expert's one thread, for this process only
    for mine, theirs in zip(here, parallel, strict=True):
        assert [e.val for e in mine.history] == [e.val for e in theirs.history]
        assert all(torch.equal(v, theirs.state_dict[k]) for k, v in mine.state_dict.items())
    # eq. 1 with α = 0.5 weights the two experts' samples differently: they differ
    first, second = (r.state_dict for r in here)
    assert not all(torch.equal(v, second[k]) for k, v in first.items())
