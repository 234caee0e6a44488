# Slurm through submitit: one single-core job per run, submitted as one job array.
#
#   pamdp train -m hydra/launcher=slurm hydra.launcher.partition=NAME \
#       discrete=dqn,ppo continuous=sac,td3 seed='range(10)'
#
# Jobs run `python` from the environment that submits them, with the submitting working
# directory; logs go to ${hydra.sweep.dir}/.submitit/. A job that reaches `timeout_min` is
# requeued up to `max_num_timeout` times and resumes from its last checkpoint (every run
# directory is resumable), so long runs survive short partitions.
defaults:
  - submitit_slurm

partition: null          # null = the cluster's default partition
timeout_min: 720
cpus_per_task: 1         # one torch thread per run (torch_threads=1)
mem_gb: 4
nodes: 1
tasks_per_node: 1
array_parallelism: 256   # at most this many runs at once
max_num_timeout: 3
account: null
qos: null
setup: null              # shell lines run before each job, e.g. ["module load python"]
