# Our own navigation task, without a preset file: move with a direction and a speed, act near
# the target. It trains with the generic preset (src/pamdp/hyperparams/generic.yaml).
id: Navigation-v0
kwargs: {}
wrapper: null
