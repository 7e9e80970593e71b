"""Chapter 4: obstacle avoidance (the QP in ``obstacle``, its compiled tick in ``tick`` and ``batch``, the full-pose
variant in ``pose``; scenarios, claims and record in ``chapter``)."""
