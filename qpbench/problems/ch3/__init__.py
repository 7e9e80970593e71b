"""Chapter 3: admittance control (the QP in ``admittance``; scenarios, claims and record in ``chapter``)."""
