"""``python -m equivsys`` runs the command line."""

from equivsys.cli import main

raise SystemExit(main())
