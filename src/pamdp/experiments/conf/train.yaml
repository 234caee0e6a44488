# `pamdp train`: one run, or with -m a sweep of runs (one per combination of the values).
#
#   pamdp train                                          # Platform's default pair (DQN-SAC)
#   pamdp train env=goal discrete=dqn continuous=sac seed=3 total_timesteps=200000
#   pamdp train +discrete.kwargs.learning_rate=3e-4      # any SB3 constructor argument
#   pamdp train -m discrete=dqn,ppo continuous=sac,td3 seed='range(5)'
#   pamdp train -m +experiment=paper_platform            # the paper's whole grid
#
# Every top-level key is checked against the schema `TrainConfig` (pamdp.experiments.config):
# unknown keys and ill-typed values are rejected before anything runs.
defaults:
  - train_schema
  - env: platform
  - algo: hybrid
  # The environment's default pair (`default_pair` in its preset file; DQN-SAC on Platform),
  # each half replaced by naming it (discrete=dqn).
  - discrete: auto
  - continuous: auto
  # -m runs jobs in local processes, one per core (hydra.launcher.n_jobs=N for fewer).
  - override hydra/launcher: joblib
  - _self_

# First level of the output directories; experiments set their own.
name: default
# Hyperparameters of the pair (pamdp.presets): tuned (src/pamdp/hyperparams/<env id>.yaml,
# the pair's block over the file's default block), paper (SB3 defaults, both partners
# sampling, equal 2048-step turns: the paper's protocol), none (pamdp's and SB3's defaults), or
# the path of a preset file of the same format (e.g. a `pamdp tune` study's best.yaml).
# Explicit settings win: +discrete.kwargs.X=... is merged over the preset's discrete block,
# and the keys below that are null by default take the preset's value only when left null.
preset: tuned
seed: 0
# PAMDP steps of the whole run, both agents together; null: the preset's budget (100000 if
# it has none).
total_timesteps: null
# PAMDP steps per agent turn: null (the preset's, else about 1000, rounded up to whole
# on-policy rollouts), one integer for both, or [discrete, continuous]; the ratio is how the
# budget is split.
turn_steps: null
# Which partner explores while the other agent learns: discrete (the default), both (the
# paper's protocol) or none (both greedy). null: the preset's.
partner_exploration: null
# Probability that the discrete partner picks k uniformly at random while the continuous agent
# learns (a floor under its own exploration): a number or lin_<p> (a linear decay from p to 0
# over the run). null: the preset's, else 0.
partner_epsilon: null
# Factor on the rewards both agents learn from (evaluations and logs stay unscaled); null: the
# preset's, else 1.
reward_scale: null
# Normalise what the agents learn from, as SB3's VecNormalize does, with running statistics per
# view (saved in the checkpoints): true (observations and rewards), obs, reward, false, or a
# mapping of VecNormalize's norm_obs, norm_reward, clip_obs, clip_reward, epsilon, e.g.
# normalize='{norm_reward: false, clip_obs: 5}'. null: the preset's, else false.
normalize: null
# Whether each off-policy agent (DQN, SAC, TD3, ...) also stores its partner's turns in its
# replay buffer, so that it learns from every step of the run. null: the preset's, else false.
share_experience: null
# Whether the continuous agent's targets bootstrap from the discrete partner's greedy k in the
# next state, not the k it explored with (needs an off-policy continuous agent). null: the
# preset's, else false.
greedy_targets: null
# Environment copies stepped together (each agent then takes one gradient step or rollout
# step per n_envs PAMDP steps). null: the preset's, else 1.
n_envs: null
# Evaluate (deterministic policy, separate environment) every eval_freq PAMDP steps, at the
# start and at the end; each evaluation also writes the resumable checkpoint. null: a tenth of
# total_timesteps, at least 10000 (an evaluation of 100 long episodes costs as much as
# thousands of training steps).
eval_freq: null
n_eval_episodes: 100
device: cpu
# torch.set_num_threads: one thread per run is fastest when runs share the cores.
torch_threads: 1
# Whether the continuous agent observes the one-hot of the chosen discrete action.
include_action: true
# Also checkpoint the off-policy agents' replay buffers (large files, but a resumed SAC/DQN
# keeps its experience instead of starting from an empty buffer).
save_replay_buffer: false
# SB3 verbosity of both agents.
verbose: 0

hydra:
  # pamdp writes .hydra/ itself once the run is accepted, so that a refused run leaves the
  # directory it refused as it was.
  output_subdir: null
  run:
    dir: runs/${name}/${env.id}/${algo.label}/seed${seed}
  sweep:
    # Deterministic (no time stamp), so re-running a sweep finds and resumes its runs. Every
    # configuration of a sweep has its own directory: ${pamdp_variant:} is `key=value,.../` of
    # the other keys the sweep varies (`+discrete.kwargs.n_steps=256,512` ->
    # .../hybrid-ppo-sac/discrete.kwargs.n_steps=256/seed0), empty when it varies only
    # env, algo, discrete, continuous and seed.
    dir: multirun/${name}
    subdir: ${env.id}/${algo.label}/${pamdp_variant:}seed${seed}
  callbacks:
    sweep_summary:
      _target_: pamdp.experiments.callbacks.SweepSummary
  help:
    app_name: pamdp train
    header: |
      pamdp train: train a PAMDP agent with two Stable-Baselines3 models (one run), or a sweep
      of runs with -m. Run directories are resumable: re-running the same configuration
      continues an interrupted run and skips a finished one.
    footer: |
      Launchers for -m: joblib (default, local processes), submitit_local, slurm
      (hydra/launcher=slurm hydra.launcher.partition=NAME), ray (hydra/launcher=ray
      +hydra.launcher.ray.init.num_cpus=N). Use --cfg job to print the composed config.
