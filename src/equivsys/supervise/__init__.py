"""Supervision: figures of merit (and, with the supervisor issue, the decision logic)."""
