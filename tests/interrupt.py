"""A callback that presses Ctrl-C for a test: SIGINT to this process at the fifth step of a run."""

import os
import signal

from stable_baselines3.common.callbacks import BaseCallback


class InterruptAtFifthStep(BaseCallback):
    def _on_step(self) -> bool:
        if self.num_timesteps == 5:
            os.kill(os.getpid(), signal.SIGINT)
        return True


class InterruptAtSixthStep(BaseCallback):
    def _on_step(self) -> bool:
        if self.num_timesteps == 6:
            os.kill(os.getpid(), signal.SIGINT)
        return True
