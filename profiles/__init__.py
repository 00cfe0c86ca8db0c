"""Bundled hyperparameter profiles (``*.toml``, data only; read by ``kicklab.profile``)."""
