"""The ``qweb`` command line: ``main`` dispatches, and each other module is one command."""
