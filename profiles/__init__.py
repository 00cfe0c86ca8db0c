"""Bundled hyperparameter profiles (TOML)."""
