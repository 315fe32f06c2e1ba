"""Stress fields in the concrete panel and roadbed (paper §5.2, Figs. 9–12, Table 8; docs/stress.md, Model)."""
