"""Tests (by layer: core, fmus, harness, crosscheck)."""
