"""Projection recurrent neural networks (the book's RNN solvers); filled by the RNN issue."""
