"""Input/output: run logs and measured-experiment CSV files."""
