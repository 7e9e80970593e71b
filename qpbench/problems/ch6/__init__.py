"""Chapter 6: motion-force control (the QP in ``motion_force``; scenarios, claims and record in ``chapter``)."""
