"""Tests of the CLI commands, one module per module of commands/."""
