# The study that settles α and C: every fold, five α, three cluster counts, three seeds,
# each up to evaluate (5 x 5 x 3 x 3 = 225 experiments; the 15 pretrainings are shared).
#   python -m amend.grid grids/study.yaml                   # this machine, local: workers
#   python -m amend.grid grids/study.yaml --cluster slurm   # SLURM jobs, slurm: below
# Format: amend/grid/spec.py. Each record lands in experiments/, named in the groups below.
name: study
params:
  expert.alpha: [0, 0.25, 0.5, 0.75, 1]
  cluster.n_clusters: [2, 3, 5]
folds: [eth, hotel, univ, zara1, zara2]
seeds: [0, 1, 2]
targets: ["evaluate@{fold}"]
into: ["sweeps/alpha-{fold}-C{n_clusters}-s{seed}"]  # reports/sweeps.md: one α sweep each
key: expert.alpha
retries: 1
local:
  workers: 1  # each experiment trains on 2 threads: one worker per 2 cores
slurm:
  partition: gpu
  jobs: 16  # SLURM jobs at once, one experiment each
  cores: 4
  memory: 16GiB
  walltime: "12:00:00"
  extra: ["--gres=gpu:1"]  # train.device: auto trains on the job's GPU
