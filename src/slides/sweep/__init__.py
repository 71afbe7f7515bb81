"""Design studies: generators yield designs, a driver evaluates them, a store records
each case as it finishes, and ranking is a pure function over the stored table."""
