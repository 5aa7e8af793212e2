"""The sensitivity of every result to the project's unstated choices (docs/choices.yaml)."""
