"""Control: the paper's vector fields and the simulation of the hybrid automaton."""
