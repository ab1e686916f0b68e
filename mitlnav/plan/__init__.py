"""Planning: decomposition (eqs. 33, 35), scheduling, the hybrid automaton and its preflight."""
