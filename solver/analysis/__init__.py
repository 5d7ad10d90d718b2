"""Post-processing and validation helpers for the MPS sloshing study.

Modules
-------
theory
    Linear sloshing theory, hydrostatics and the Martin & Moyce (1952) dam-break scalings.
peaks
    Peak, impulse, phase-average, alignment and noise analysis of wall-pressure series.
reference
    Published reference data (Martin & Moyce 1952 tables, Hu-Kashiwagi-Kishev 2004 set-up).
experiments
    Loader for measured probe series stored under ``data/experiments/``.
"""
