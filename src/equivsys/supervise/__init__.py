"""Supervision (thesis section V-E): figures of merit, checks, model assembly and the decision
logic of figures V-3 (:mod:`restructure`) and V-4 (:mod:`model_building`)."""
