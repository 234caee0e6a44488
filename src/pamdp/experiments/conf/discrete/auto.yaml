# The discrete half of the environment's default pair (`default_pair` in its preset file,
# src/pamdp/hyperparams/<env id>.yaml; ppo-sac where it names none).
name: ${pamdp_default_pair:discrete}
kwargs: {}
