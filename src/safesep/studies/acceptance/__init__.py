"""Whether a run is accepted: the checks of Table 1 and the verdict, the safety case (truth and
linear model on the same samples), the acceptance rule as chance constraints, the per-sample
evidence of a report run.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
