"""Reports: figures, tables and the reproduction report (the only layer that draws)."""
