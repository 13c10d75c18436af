# tests for viz/
