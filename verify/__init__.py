"""verify: formal checks of hybrid automata (sympy -> z3), reachability, cross-validation."""
