"""Names of the info contract (docs/design.md §5) that more than one layer reads."""

__all__ = ["NO_FUTURE_VALUE"]

# A step whose value is its reward alone: the learner bootstraps no future from its next state
# (GraspabilityReward sets it on a push that gained nothing; CompactReplayBuffer honours it).
NO_FUTURE_VALUE = "no_future_value"
