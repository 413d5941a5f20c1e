"""Plots and reports; they depend on the core, never the other way."""
