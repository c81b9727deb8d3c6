"""``python -m equivsys.cli`` is ``python -m equivsys``."""

import runpy

runpy.run_module("equivsys", run_name="__main__", alter_sys=True)
