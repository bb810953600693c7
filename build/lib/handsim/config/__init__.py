"""Scenario files: the schema machinery, the tables every kind has, the loader, the reference."""
