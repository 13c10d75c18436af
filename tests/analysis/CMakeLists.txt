# tests for analysis/
