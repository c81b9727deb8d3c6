"""Suboptimal LQG compensator design (chapter V).

Placeholder package: the compensator issue fills it.
"""
