# Sliding (gym-hybrid): Moving with momentum; the heading is only the direction of thrust.
id: Sliding-v0
kwargs: {}
wrapper: null
