"""Benchmarks: each kernel timed beside a straightforward reference in the same run."""
