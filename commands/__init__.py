"""kicklab subcommands: one thin module per command."""
