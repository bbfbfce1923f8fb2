//! rocktrack-assign: Deterministic linear sum assignment (shortest augmenting path, SciPy-compatible) and greedy matching. (Work in progress.)
