"""Analysis of result files: aggregation, statistics, tables, figures, claim checks."""
