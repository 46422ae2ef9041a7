"""Benchmarks (not tests): each writes Markdown to benchmarks/results/<area>.md."""
