"""The text and JSON the commands print, one module per command family.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
