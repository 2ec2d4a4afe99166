"""What the release is safe over: the solar-activity scenarios and the envelope of the verdict,
the admissible |p| band on the truth model, and the safety horizon in time.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
