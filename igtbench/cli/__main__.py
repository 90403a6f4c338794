"""``python -m igtbench.cli``."""

from igtbench.cli import main

main()
