"""Design and analysis helpers that python-control does not provide.

- :mod:`hydroservo.analysis.rootlocus`: closed-loop poles against a feedback gain, root-locus
  data sorted into branches, breakaway points and gains, dominant poles, the gain for a damping
  ratio, the largest stable gain.
- :mod:`hydroservo.analysis.metrics`: step-response and frequency-response metrics from plain
  arrays.

Computing only; drawing lives in :mod:`hydroservo.plots`.
"""
