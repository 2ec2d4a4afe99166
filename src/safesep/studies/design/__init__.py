"""The design search: candidates and objective, the verdict's rule along each trajectory, the
optimizer, its confirmation, Pareto fronts, robustness, trade studies, the design chart,
the design under J2 and the releases in ground contacts.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
