"""Evaluation: state coverage, rollouts of the learned skills, figures."""

from discodance.eval.coverage import coverage, coverage_counts, reachable_buckets

__all__ = ["coverage", "coverage_counts", "reachable_buckets"]
