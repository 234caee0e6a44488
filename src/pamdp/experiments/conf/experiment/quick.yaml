# @package _global_
# A short run (8192 PAMDP steps) to try the pipeline end to end:
#   pamdp train +experiment=quick [env=goal] [discrete=dqn continuous=sac]
name: quick
total_timesteps: 8192
eval_freq: 2048
n_eval_episodes: 10
