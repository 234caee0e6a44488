# Goal (Masson et al., 2016): robot soccer, score past a keeper.
id: Goal-v0
kwargs: {}
wrapper: null
