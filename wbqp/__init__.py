"""wbqp: whole-body motion of mobile manipulators.

Pipeline of one control tick::

    reference (DMP) -> executor -> resolver (baseline split+WDLS | QP) -> simulator -> scanner -> metrics
"""

__version__ = "0.1.0"
