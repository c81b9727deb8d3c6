"""Minimal MIMO state-space realization from shared-denominator transfer functions (chapter IV).

Placeholder package: the realization issue fills it (``realize(model, method=...)``).
"""
