"""kicklab tests."""
