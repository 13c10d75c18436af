# Benchmarks print their figures; they are not tests.
