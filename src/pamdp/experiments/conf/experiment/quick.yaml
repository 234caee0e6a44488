# @package _global_
# A short run to try the pipeline end to end (seconds for PPO-PPO, about 90 s for SAC pairs):
#   pamdp train +experiment=quick [env=goal] [discrete=dqn continuous=sac]
name: quick
total_timesteps: 8192
eval_freq: 2048
n_eval_episodes: 10
