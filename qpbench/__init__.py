"""qpbench: build, solve and certify the QPs of redundant-manipulator control."""
