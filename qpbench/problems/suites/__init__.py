"""The suites built from the book: the default suite (its chapters' instances) and the scaling suite."""
