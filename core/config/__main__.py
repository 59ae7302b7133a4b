"""``python -m rockcd.core.config``: print or write the generated config docs."""

from rockcd.core.config.docs import main

main()
