"""Chapter 1: repeatable motion planning (the QP in ``repeatability``; scenarios, claims and record in ``chapter``)."""
