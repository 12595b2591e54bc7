import torch

from amend.moe.ranking import best_expert, errors_by_cluster, ranks


def test_ranks_per_sample():
    errors = torch.tensor([[0.3, 0.1, 0.2], [1.0, 1.0, 0.5]])
    # row 2: a tie between experts 0 and 1 goes to the lower index
    assert ranks(errors).tolist() == [[3, 1, 2], [2, 3, 1]]


def test_best_expert_by_rank_sum_then_fde_then_index():
    ade = torch.tensor([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 1.0, 1.0]])
    fde = torch.tensor([[1.0, 2.0, 3.0], [3.0, 2.0, 1.0], [2.5, 3.0, 1.0], [1.0, 1.0, 1.0]])
    # row 0: ranks sum 2, 4, 6 -> expert 0
    # row 1: ranks sum 1+3, 2+2, 3+1 = 4, 4, 4 -> lowest FDE: expert 2
    # row 2: ranks sum 1+2, 2+3, 3+1 = 3, 5, 4 -> expert 0 (although expert 2 has lower FDE)
    # row 3: all tied -> ranks 1,2,3 for both -> sums 2, 4, 6 -> expert 0
    assert best_expert(ade, fde).tolist() == [0, 2, 0, 0]


def test_errors_by_cluster():
    ade = torch.tensor([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    fde = 2 * ade
    table = errors_by_cluster(ade, fde, torch.tensor([0, 0, 1]), 2)
    rows = {(r.expert, r.cluster): (r.n, r.ade, r.fde) for r in table.itertuples()}
    assert rows == {
        (0, 0): (2, 2.0, 4.0),
        (0, 1): (1, 5.0, 10.0),
        (1, 0): (2, 3.0, 6.0),
        (1, 1): (1, 6.0, 12.0),
    }
