"""The `fruitpack` subcommands, one module per group, each with its parsers (`register`) and
handlers; fruitpack.cli puts them together."""

GROUPS = ("run", "evaluate", "calibrate", "data", "tools")
