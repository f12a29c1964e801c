"""``python -m organoid_cli.cli``: the ``organoid`` command."""
from .app import app

app()
