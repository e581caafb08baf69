"""A callback that presses Ctrl-C for a test: raises KeyboardInterrupt at the fifth step of a run."""

from stable_baselines3.common.callbacks import BaseCallback


class InterruptAtFifthStep(BaseCallback):
    def _on_step(self) -> bool:
        if self.n_calls == 5:
            raise KeyboardInterrupt
        return True
