"""Chapter 5: compliance control (the QP in ``compliance``; scenarios, claims and record in ``chapter``)."""
