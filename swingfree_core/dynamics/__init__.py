"""Dynamics: the state layout, the load, the models and plants that step it, and the state
estimate from mocap. The lowest layer: it imports nothing else of the core but the shared
``defaults`` and ``errors``."""
