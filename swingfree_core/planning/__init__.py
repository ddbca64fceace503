"""Planning: action grids, the value function and its psi files, the exact and brute-force
greedy argmax, greedy trajectory generation, the arrival rule and learning (AVI). Imports only
from ``dynamics`` below it."""
