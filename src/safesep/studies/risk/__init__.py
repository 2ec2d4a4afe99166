"""The probability of collision: rare-event estimators along the whole timeline, their checks,
P(d_min < d), and the conjunction-grade Pc of the nominal plan's close approaches.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
