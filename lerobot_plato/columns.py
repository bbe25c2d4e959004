"""Names of the play-dataset columns the learners read (one definition for the data builders and the policies)."""

STATE = "observation.state"  # robot proprioception (env `agent_pos`)
ENV_STATE = "observation.environment_state"  # object state (env `environment_state`)
ACTION = "action"  # what the env consumed
CONTACT = "observation.contact"  # raw per-frame contact: a training label, never a network input
GOAL = "observation.goal"  # goal object state, provided by the goal-conditioned env at evaluation
SEGMENT_INDEX = "segment_index"  # interaction index per frame (analysis only)
PRIMITIVE = "primitive"  # scripted primitive acting, "human" for teleop (analysis only)
