# Platform (Masson et al., 2016): run, hop and leap across three platforms.
id: Platform-v0
kwargs: {}
wrapper: null
