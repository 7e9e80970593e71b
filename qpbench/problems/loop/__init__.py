"""The closed loop: the scenario contract, the trajectory it yields, the engine that runs it (plain, fast, batched)."""
