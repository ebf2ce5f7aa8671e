"""scripts/checks — the tree checks the test suite runs (layout, boundaries, function length,
comments); docs/architecture.md describes the rules."""
