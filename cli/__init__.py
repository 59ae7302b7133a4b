"""The ``rockcd`` command line: one module per command group, no numerics here."""
