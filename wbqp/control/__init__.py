"""The control layer: the resolver interface, the baseline and the QP resolvers, the executors and the closed loop.
It ends there: nothing in it imports the experiment layer, the recorder or the viewer (tests/core/test_layering.py).
"""
