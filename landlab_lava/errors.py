"""Exceptions of landlab-lava."""


class LavaFlowInstabilityError(RuntimeError):
    """A simulation went unstable; the message says which condition broke,
    at which step and simulated time, and what step size would have held.

    The state written before the failing step is kept: grid fields hold the
    last completed call of ``run_one_step`` and output files stay readable.
    """

    def __init__(self, condition, step, time, message, safe_step=None):
        self.condition = condition
        self.step = step
        self.time = time
        self.safe_step = safe_step
        text = f"{condition} at step {step}, t = {time:.6g} s: {message}"
        if safe_step is not None:
            text += f"; a step of {safe_step:.3g} s or less would have held"
        super().__init__(text)
