"""``python -m satplanner`` runs the CLI."""

from satplanner.cli.main import main

main()
