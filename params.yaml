# Every hyperparameter of the pipeline; change one with `dvc exp run -S key=value`.
# Validated by amend/config/<section>.py: an unknown key or a value out of range stops the
# stage; a stage reads only the params its dvc.yaml entry lists.
folds:
- eth
- hotel
- univ
- zara1
- zara2
seed: 0

data:  # DESIGN §1
  min_history: 2  # observed points a train/val sample needs (Trajectron++); test uses 8
  radius_m: 3.0  # neighbours within this distance at the current step
  derivative: backward  # backward (leak-free) | central (legacy protocol, LEAKS the future)
  rotate_heading: true  # AMEND: last direction of motion along +y
  heading_min_speed_mps: 0.1  # slower agents are left unrotated
  augment_rotation_deg: 15  # training-time rotation by random multiples of this; 0 = off

backbone:  # DESIGN §4: the backbone AMEND runs over (a key of backbones) and the shared sizes
  name: ewta
  n_hypotheses: 20
  dropout: 0.25

backbones:  # what each backbone is: amend/models/<name>.py, its row name (label), its own settings
  trajectron:  # Trajectron++'s CVAE (DESIGN §7)
    label: Traj++ (CVAE)
    n_values: 25  # one discrete latent variable with this many values
    future_dim: 32  # bidirectional LSTM over the future, per direction
    hidden_dim: 128  # decoder GRU
    log_likelihood_max: 6.0  # per step
    kl_min: 0.07  # free bits
    mlp_dropout: 0.1
  ewta:
    label: Traj++ EWTA
  contrastive:  # CFTP (DESIGN §7)
    label: Contrastive (CFTP)
    weight: 100.0  # total loss = EWTA + weight x mean contrastive loss
  fend:  # FEND re-implemented (DESIGN §7)
    label: FEND (re-implemented)
    contrastive_from: 16  # first epoch with the contrastive terms
    momentum: 0.9  # of the momentum copy, updated once per epoch
  transformer:  # self-attention over the observed steps, an MLP decoder (docs/method.md)
    label: Transformer EWTA
    latent_dim: 64
    heads: 4
    layers: 2
    feedforward: 128
    decoder_hidden: 256

train:  # the one training loop: backbone, experts, router (DESIGN §4)
  max_steps: 18000  # budget in optimiser steps (eth: about 124 epochs); stop_patience may end it earlier
  batch_size: 256
  lr: 1.0e-3
  lr_decay: 0.99975  # per step: 0.99975^18000 = 0.011, the paper's 0.9999^(300 epochs x 147) = 0.012
  clip_value: 1.0
  ewta_patience: 2  # epochs without validation improvement before n *= 0.8
  stop_patience: 10
  eval_batch_size: 4096
  device: auto  # auto = CUDA when torch finds a device, else the CPU; or cpu, cuda
  bf16: false  # bfloat16 autocast of training, on CUDA only (off: float32 throughout)

cluster:  # DESIGN §5.2
  basis: latent  # latent | trajectory
  n_clusters: 3
  n_init: 10

expert:  # DESIGN §5.3, paper eq. 1
  alpha: 0.5
  init: scratch  # scratch | pretrained

route:  # which selection is the headline AMEND row
  method: router  # router | cluster

baselines:  # DESIGN §7: Table I's other rows by backbone name, each trained like the backbone (baseline@)
  methods: [trajectron, contrastive, transformer]
  train:  # per method, the train keys its own schedule changes ({} = none)
    # Trajectron++: x0.9999 per step; its best-of-20 is fastest at batch 256 (docs/speed.md)
    trajectron: {lr_decay: 0.9999, eval_batch_size: 256}
    contrastive: {}
    transformer: {}

fend:  # DESIGN §7: FEND re-implemented on ETH-UCY (fend-autoencoder -> fend-classes -> fend)
  granularities: [20, 50, 100]  # K-means class counts on the autoencoder codes
  n_init: 3
  autoencoder_samples: 8192  # seeded random subsets of train and val the autoencoder fits
  autoencoder_train: {max_steps: 600, stop_patience: 2}
  epochs: 25
  train: {lr: 3.0e-3, lr_decay: 0.9999}  # FEND's schedule: train keys it changes

beyond:  # Table IV and the router diagnostics (docs/beyond.md): off until folds are listed
  folds: []  # e.g. [univ]: its stages (weighted, ensemble, distill, soft-router, diagnose) run there
  weighted:  # a. EWTA with loss weights of one form, its grid's value chosen on val (0 = plain EWTA)
    # percentile: 1 + beta x difficulty percentile | top: 1 + boost on the hardest q % | focal.
    # The study's: the lowest validation score of the explore records (reports/table4.md)
    form: focal
    betas: [0.0, 1.0, 3.0, 10.0, 30.0]
    top_percents: [1.0, 3.0, 5.0, 10.0, 20.0]
    boost: 3.0
    gammas: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0]  # focal: EWTA loss x (loss / batch mean)^gamma, detached
  ensemble: {iterations: 10}  # b. the C experts' C x 20 hypotheses -> 20 by K-means on endpoints
  seed_ensemble: {members: 3}  # the backbone of seeds seed, seed + 1, ... pooled, reduced to 20
  distill:  # c. one EWTA: its loss + weight x coverage of a teacher's 20 hypotheses, per student
    weight: 1.0
    # ensemble: the experts' ensemble teaches | seed_ensemble: the seed ensemble teaches |
    # weighted: the experts' ensemble teaches a student under the weights weighted chose.
    # The study's: the lowest validation score of the explore records (reports/table4.md)
    students: [seed_ensemble]
  soft_router: {temperatures_m: [0.1, 0.5]}  # d. targets softmax(-minFDE / tau); tau chosen on val

tracking:
  experiment: amend
