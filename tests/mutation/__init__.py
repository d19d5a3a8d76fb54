"""The mutation tool (validation.mutation): its argument checks, mutant lists, representative mutants in-process."""
