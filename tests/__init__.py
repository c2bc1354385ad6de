"""The qigraph test suite (a package, so that its helper modules are importable)."""
