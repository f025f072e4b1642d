"""Arm constraints of the paper (Sec. III-C): costs, value g(x) = min_q f(x, q), and its gradient."""
