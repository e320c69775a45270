"""Numbers from models and traces, numpy in and out: poles, root loci, responses, statics,
sampled-data stability, limit cycles, contact studies and the rig's collision pipeline."""

__all__: list[str] = []
