"""File formats: CCSDS OPM/OEM (502.0-B-3) and CDM (508.0-B-1), TLE and OMM, reference
frames, the carrier from any of them, and the space-weather indices file.

Layer of docs/architecture.md (tests/test_architecture.py: SUBLAYERS).
"""
