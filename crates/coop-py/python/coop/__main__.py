"""``python -m coop run scenarios/low_uncertainty.toml``: the coop CLI."""

from coop._cli import main

main()
