"""The `uwbloc` command line: one module per subcommand, wired in main.py."""
