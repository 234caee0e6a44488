# HybridPolicy: the discrete agent (group `discrete`) picks k, the continuous agent
# (group `continuous`) picks its parameters. `label` names the method in output paths.
name: hybrid
label: hybrid-${discrete.name}-${continuous.name}
kwargs: {}
