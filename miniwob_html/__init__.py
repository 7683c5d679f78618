"""Bundled task pages (HTML, JS, JSON metadata) and their shared runtime and data."""
