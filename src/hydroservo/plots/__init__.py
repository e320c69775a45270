"""Drawing only: matplotlib figures of data computed by :mod:`hydroservo.analysis`."""
