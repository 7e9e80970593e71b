"""An example qpbench plug-in: the solver ``example-kkt`` and the suite ``example-equality``."""
