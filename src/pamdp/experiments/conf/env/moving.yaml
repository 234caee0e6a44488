# Moving (gym-hybrid): drive to a target disc and stop inside it; motion follows the heading.
id: Moving-v0
kwargs: {}
wrapper: null
