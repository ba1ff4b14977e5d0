"""The pipeline's one error type: a stage failed, and the message says which and why."""


class PipelineError(RuntimeError):
    """A stage failed; the message says which and why."""
