"""Sub-commands of the ``aerohook`` CLI: each module defines ``register(subparsers)``
which adds its parser and sets ``func`` to a callable taking the parsed args."""
