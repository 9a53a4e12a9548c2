"""Sub-commands of the ``floatsys`` CLI, one module each (see floatsys.cli)."""
