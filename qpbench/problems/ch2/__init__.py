"""Chapter 2: minimum velocity norm (the QP in ``mvn``; scenarios, claims and record in ``chapter``)."""
