"""Benchmarks that print their numbers beside a baseline measured in the same run."""
