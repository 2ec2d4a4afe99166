"""Failure modes of the release (the mission's ``[failure_modes]``, the CLI's ``contingency``):
each case flown on the truth model, recontact at the release, the third maneuver, and the
recovery with its deadlines.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
