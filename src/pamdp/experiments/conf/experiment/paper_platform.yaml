# @package _global_
# The paper's grid on Platform: 3 discrete x 5 continuous agents, 50 seeds each (750 runs), SB3
# defaults with the paper's coordination (preset=paper: both partners sampling, 2048-step
# turns), a budget of 1,000,000 PAMDP steps per run and 250 evaluation episodes per
# evaluation (the SARL protocol). Run the grid with
#   pamdp train -m +experiment=paper_platform [hydra/launcher=slurm ...]
# and aggregate it with `pamdp report multirun/paper_platform`.
defaults:
  - override /env: platform

name: paper_platform
preset: paper
total_timesteps: 1000000
eval_freq: 20000
n_eval_episodes: 250

hydra:
  sweeper:
    params:
      discrete: dqn,ppo,a2c
      continuous: sac,td3,ddpg,ppo,a2c
      seed: range(50)
