"""How a step of the picking loop fails: the reason is the message, the class says what the loop
does next (retry, next candidate or view, wait for a dependency, end the attempt)."""


class StepFailed(RuntimeError):
    """A cell call that could not be done (the reason is the message)."""


class ReflexStop(StepFailed):
    """A step ended by a collision reflex (the robot was recovered): an attempt has failed; a
    nudge has been made as far as it went."""


class NothingGraspable(StepFailed):
    """The call worked and found nothing to grasp (no fruit segmented, no grasp on any)."""


class DependencyDown(StepFailed):
    """Something the step needs is not there (a node that died or does not answer, a camera
    that sends no fresh frames). Not a failure of the step: the loop waits with backoff, says
    so in its state, and runs the step again once the dependency is back, up to
    `PickingLoop.dependency_wait_s`."""


class SlipInCarry(StepFailed):
    """The held fruit slipped during a dispose (fruitpack.loop.slip) and the arm was stopped.
    held: the fingers still hold it (it was then carried back over the crate to be let go
    there); otherwise it fell."""

    def __init__(self, message: str, held: bool):
        super().__init__(message)
        self.held = held
